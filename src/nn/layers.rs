//! Each layer's forward pass next to the backward pass that differentiates it (micrograd's
//! habit), and [`LayerSpec::forward`] / [`LayerSpec::backward`], the one place that picks a
//! layer's pair. `Mlp` runs one loop over its layers per pass.
//!
//! Every sum has a fixed order written in the source (the matrix kernel sums in increasing k,
//! whatever its blocking), so results are bit-identical across platforms.

use super::kernels::{gemm_acc, gemm_acc_at, tanh, transpose_into};
use super::mlp::{LayerSpec, BN_EPS};

/// What a batch norm layer's training forward keeps for its backward.
#[derive(Clone, Debug, Default)]
pub(super) struct BnCache {
    xhat: Vec<f32>,
    inv_std: Vec<f32>,
    /// Whether the forward normalised with the batch's statistics.
    batch_stats: bool,
}

/// A layer's non-learned state (batch norm's running statistics) in one pass: updated by a
/// training pass, only read by an eval or inference pass.
pub(super) enum Running<'a> {
    Update(&'a mut [f32]),
    Read(&'a [f32]),
}

/// Scratch a backward pass reuses between calls.
#[derive(Clone, Debug, Default)]
pub(super) struct Scratch {
    /// The transposes of the linear layers' weights.
    transposed_w: Vec<f32>,
}

impl LayerSpec {
    /// `y = layer(x)` over `batch` rows, `p` being the layer's parameters.
    pub(super) fn forward(
        &self,
        p: &[f32],
        running: Running,
        x: &[f32],
        batch: usize,
        y: &mut Vec<f32>,
        bn: &mut BnCache,
    ) {
        match *self {
            LayerSpec::Linear { inputs, outputs } => linear_forward(p, inputs, outputs, x, batch, y),
            LayerSpec::Tanh => tanh_forward(x, y),
            LayerSpec::Relu => relu_forward(x, y),
            LayerSpec::Affine { features } => affine_forward(p, features, x, y),
            LayerSpec::BatchNorm { features, momentum, eps } => {
                batch_norm_forward(p, running, features, momentum, eps, x, batch, y, bn)
            }
        }
    }

    /// Given ∂loss/∂y (`dy`) for the forward that took `x` to `y`: adds ∂loss/∂params into `gp`
    /// and, if `need_dx`, writes ∂loss/∂x into `dx` (cleared first).
    #[allow(clippy::too_many_arguments)] // one layer's operands, spelled out
    pub(super) fn backward(
        &self,
        p: &[f32],
        gp: &mut [f32],
        x: &[f32],
        y: &[f32],
        dy: &[f32],
        batch: usize,
        dx: &mut Vec<f32>,
        need_dx: bool,
        bn: &BnCache,
        scratch: &mut Scratch,
    ) {
        dx.clear();
        match *self {
            LayerSpec::Linear { inputs, outputs } => {
                linear_backward(p, gp, inputs, outputs, x, dy, batch, dx, need_dx, &mut scratch.transposed_w)
            }
            LayerSpec::Tanh => tanh_backward(y, dy, dx),
            LayerSpec::Relu => relu_backward(x, dy, dx),
            LayerSpec::Affine { features } => affine_backward(p, gp, features, x, dy, dx),
            LayerSpec::BatchNorm { features, .. } => batch_norm_backward(p, gp, features, bn, dy, batch, dx),
        }
    }
}

// --- Linear: y = x · W + b (W input-major) ---

fn linear_forward(p: &[f32], inputs: usize, outputs: usize, x: &[f32], batch: usize, y: &mut Vec<f32>) {
    let (w, b) = p[..inputs * outputs + outputs].split_at(inputs * outputs);
    y.clear();
    for _ in 0..batch {
        y.extend_from_slice(b);
    }
    gemm_acc(batch, inputs, outputs, x, w, y);
}

#[allow(clippy::too_many_arguments)] // one kernel, its operands spelled out
fn linear_backward(
    p: &[f32],
    gp: &mut [f32],
    inputs: usize,
    outputs: usize,
    x: &[f32],
    dy: &[f32],
    batch: usize,
    dx: &mut Vec<f32>,
    need_dx: bool,
    wt: &mut Vec<f32>,
) {
    let w = &p[..inputs * outputs];
    let (gw, gb) = gp.split_at_mut(inputs * outputs);
    // ∂W += xᵀ · dy (x read in place, batch × inputs), ∂b += Σ_rows dy.
    gemm_acc_at(inputs, batch, outputs, x, dy, gw);
    for d in dy.chunks_exact(outputs) {
        for (g, &di) in gb.iter_mut().zip(d) {
            *g += di;
        }
    }
    if need_dx {
        // ∂x = dy · Wᵀ.
        // Every element is overwritten: resizing (a no-op after the first minibatch) is enough.
        wt.resize(inputs * outputs, 0.0);
        transpose_into(w, inputs, outputs, wt);
        dx.clear();
        dx.resize(batch * inputs, 0.0);
        gemm_acc(batch, outputs, inputs, dy, wt, dx);
    }
}

// --- Tanh: y = tanh x; ∂x = ∂y · (1 − y²) ---

fn tanh_forward(x: &[f32], y: &mut Vec<f32>) {
    y.resize(x.len(), 0.0);
    tanh(x, y);
}

fn tanh_backward(y: &[f32], dy: &[f32], dx: &mut Vec<f32>) {
    dx.extend(dy.iter().zip(y).map(|(&d, &y)| d * (1.0 - y * y)));
}

// --- ReLU: y = max(x, 0); ∂x = ∂y where x > 0 ---

fn relu_forward(x: &[f32], y: &mut Vec<f32>) {
    y.clear();
    y.extend(x.iter().map(|&v| v.max(0.0)));
}

fn relu_backward(x: &[f32], dy: &[f32], dx: &mut Vec<f32>) {
    dx.extend(dy.iter().zip(x).map(|(&d, &x)| if x > 0.0 { d } else { 0.0 }));
}

// --- Affine: the study's eval-mode batch norm ---

/// The study's eval-mode batch norm: y = γ · x / √(1 + ε) + β.
fn affine_scale() -> f32 {
    1.0 / (1.0 + BN_EPS).sqrt()
}

fn affine_forward(p: &[f32], features: usize, x: &[f32], y: &mut Vec<f32>) {
    let (gamma, beta) = (&p[..features], &p[features..2 * features]);
    let s = affine_scale();
    y.clear();
    for row in x.chunks_exact(features) {
        y.extend(row.iter().zip(gamma).zip(beta).map(|((&v, &g), &b)| g * (v * s) + b));
    }
}

fn affine_backward(p: &[f32], gp: &mut [f32], features: usize, x: &[f32], dy: &[f32], dx: &mut Vec<f32>) {
    let gamma = &p[..features];
    let (ggamma, gbeta) = gp.split_at_mut(features);
    let s = affine_scale();
    for (row, d) in x.chunks_exact(features).zip(dy.chunks_exact(features)) {
        for f in 0..features {
            ggamma[f] += d[f] * (row[f] * s);
            gbeta[f] += d[f];
            dx.push(d[f] * gamma[f] * s);
        }
    }
}

// --- BatchNorm: batch statistics in training, running statistics otherwise ---

#[allow(clippy::too_many_arguments)] // one kernel, its operands spelled out
fn batch_norm_forward(
    p: &[f32],
    running: Running,
    features: usize,
    momentum: f32,
    eps: f32,
    x: &[f32],
    batch: usize,
    y: &mut Vec<f32>,
    bn: &mut BnCache,
) {
    let (gamma, beta) = (&p[..features], &p[features..2 * features]);
    let BnCache { xhat, inv_std, batch_stats } = bn;
    inv_std.clear();
    xhat.clear();
    y.clear();
    let mut mean = vec![0.0f32; features];
    // A batch of one has no statistics: it is normalised by the running ones, as in eval.
    *batch_stats = matches!(running, Running::Update(_)) && batch > 1;
    match running {
        Running::Update(running) if *batch_stats => {
            let mut var = vec![0.0f32; features];
            for row in x.chunks_exact(features) {
                for f in 0..features {
                    mean[f] += row[f];
                }
            }
            mean.iter_mut().for_each(|m| *m /= batch as f32);
            for row in x.chunks_exact(features) {
                for f in 0..features {
                    let d = row[f] - mean[f];
                    var[f] += d * d;
                }
            }
            let (rm, rv) = running.split_at_mut(features);
            for f in 0..features {
                let biased = var[f] / batch as f32;
                inv_std.push(1.0 / (biased + eps).sqrt());
                let unbiased = var[f] / (batch - 1) as f32;
                rm[f] = (1.0 - momentum) * rm[f] + momentum * mean[f];
                rv[f] = (1.0 - momentum) * rv[f] + momentum * unbiased;
            }
        }
        Running::Update(running) => read_running(running, &mut mean, inv_std, features, eps),
        Running::Read(running) => read_running(running, &mut mean, inv_std, features, eps),
    }
    for row in x.chunks_exact(features) {
        for f in 0..features {
            let h = (row[f] - mean[f]) * inv_std[f];
            xhat.push(h);
            y.push(gamma[f] * h + beta[f]);
        }
    }
}

/// Eval mode: the running mean, and 1/σ from the running variance.
fn read_running(running: &[f32], mean: &mut [f32], inv_std: &mut Vec<f32>, features: usize, eps: f32) {
    let (rm, rv) = running.split_at(features);
    mean.copy_from_slice(rm);
    inv_std.extend(rv.iter().map(|&v| 1.0 / (v + eps).sqrt()));
}

fn batch_norm_backward(
    p: &[f32],
    gp: &mut [f32],
    features: usize,
    bn: &BnCache,
    dy: &[f32],
    batch: usize,
    dx: &mut Vec<f32>,
) {
    let BnCache { xhat, inv_std, batch_stats } = bn;
    let gamma = &p[..features];
    let (ggamma, gbeta) = gp.split_at_mut(features);
    let mut sum_dy = vec![0.0f32; features];
    let mut sum_dy_xhat = vec![0.0f32; features];
    for (h, d) in xhat.chunks_exact(features).zip(dy.chunks_exact(features)) {
        for f in 0..features {
            sum_dy[f] += d[f];
            sum_dy_xhat[f] += d[f] * h[f];
        }
    }
    for f in 0..features {
        ggamma[f] += sum_dy_xhat[f];
        gbeta[f] += sum_dy[f];
    }
    let n = batch as f32;
    for (h, d) in xhat.chunks_exact(features).zip(dy.chunks_exact(features)) {
        for f in 0..features {
            let v = if *batch_stats {
                // ∂/∂x of γ·(x − μ_B)/σ_B: the batch mean and variance depend on x too.
                gamma[f] * inv_std[f] * (d[f] - sum_dy[f] / n - h[f] * sum_dy_xhat[f] / n)
            } else {
                gamma[f] * inv_std[f] * d[f]
            };
            dx.push(v);
        }
    }
}
