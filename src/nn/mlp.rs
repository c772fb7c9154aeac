//! A multi-layer perceptron built from a list of layers, with batched forward and backward.
//!
//! All parameters of a network live in one flat `Vec<f32>` (and their gradients in another of the
//! same length), each layer owning a contiguous range. That keeps the optimiser, gradient
//! clipping, L2 penalties, policy files and posting weights to a web worker trivial: they all see
//! one slice.
//!
//! Layers and their parameter layout:
//! - `Linear { inputs, outputs }`: weights stored input-major (`w[i · outputs + o]`), then the
//!   biases. Input-major lets the forward pass and the weight gradient run as `y += x_i · w_i`
//!   row updates, which vectorise without reordering any sum.
//! - `Tanh`, `Relu`: no parameters.
//! - `Affine { features }`: the study's "batch norm" as it really ran — `BatchNorm1d` left in
//!   eval mode with running statistics 0 and 1, i.e. `y = γ · x / √(1 + ε) + β`, a learned
//!   per-feature affine map (seed notes §3). Parameters γ then β.
//! - `BatchNorm { features, momentum, eps }`: a real batch norm. In training mode it normalises
//!   with the batch's statistics (biased variance) and updates running statistics with
//!   PyTorch's convention `running = (1 − momentum) · running + momentum · batch` (unbiased
//!   variance); in eval mode it uses the running statistics. Parameters γ then β; the running
//!   mean and variance are buffers, not parameters.
//!
//! Every sum has a fixed order written in the source (the matrix kernel sums in increasing k,
//! whatever its blocking), so results are bit-identical across platforms.

use serde::{Deserialize, Serialize};

use super::kernels::{gemm_acc, gemm_acc_at, kernels, transpose_into};

/// `BatchNorm1d`'s ε in the study (PyTorch's default).
pub const BN_EPS: f32 = 1e-5;

/// One layer of an [`Mlp`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum LayerSpec {
    Linear {
        inputs: usize,
        outputs: usize,
    },
    Tanh,
    Relu,
    /// The study's eval-mode batch norm: a learned per-feature affine map.
    Affine {
        features: usize,
    },
    /// A real batch norm (batch statistics in training, running statistics in eval).
    BatchNorm {
        features: usize,
        momentum: f32,
        eps: f32,
    },
}

impl LayerSpec {
    fn param_count(&self) -> usize {
        match *self {
            LayerSpec::Linear { inputs, outputs } => inputs * outputs + outputs,
            LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } => 2 * features,
            LayerSpec::Tanh | LayerSpec::Relu => 0,
        }
    }

    fn buffer_count(&self) -> usize {
        match *self {
            LayerSpec::BatchNorm { features, .. } => 2 * features,
            _ => 0,
        }
    }

    /// Output width given the input width, or an error if the layer cannot take it.
    fn output_width(&self, input: usize) -> Result<usize, String> {
        match *self {
            LayerSpec::Linear { inputs, outputs } => {
                if inputs != input {
                    return Err(format!("linear layer expects {inputs} inputs but receives {input}"));
                }
                if inputs == 0 || outputs == 0 {
                    return Err("a linear layer needs at least one input and one output".into());
                }
                Ok(outputs)
            }
            LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } => {
                if features != input {
                    return Err(format!("normalisation layer has {features} features but receives {input}"));
                }
                Ok(input)
            }
            LayerSpec::Tanh | LayerSpec::Relu => Ok(input),
        }
    }
}

/// A feed-forward network: its layers, one flat parameter vector and its gradient.
#[derive(Clone, Debug)]
pub struct Mlp {
    layers: Vec<LayerSpec>,
    /// Start of each layer's parameters in `params` (and buffers in `buffers`).
    param_at: Vec<usize>,
    buffer_at: Vec<usize>,
    pub params: Vec<f32>,
    pub grads: Vec<f32>,
    /// Non-learned state (batch norm running statistics).
    pub buffers: Vec<f32>,
    inputs: usize,
    outputs: usize,
    /// Training mode: batch norm uses batch statistics and updates its running statistics.
    pub training: bool,
    cache: Cache,
}

/// What the last `forward` kept for `backward`.
#[derive(Clone, Debug, Default)]
struct Cache {
    batch: usize,
    /// `acts[l]` is the input of layer l; `acts[len]` is the network's output.
    acts: Vec<Vec<f32>>,
    /// Per batch-norm layer: x̂ and 1/σ of the last training-mode forward.
    bn_xhat: Vec<Vec<f32>>,
    bn_inv_std: Vec<Vec<f32>>,
    /// Whether each batch-norm layer ran with batch statistics in the last forward.
    bn_batch_stats: Vec<bool>,
    grad_a: Vec<f32>,
    grad_b: Vec<f32>,
    /// Scratch for the transposes of the linear layers' backward pass, kept between calls.
    transposed_w: Vec<f32>,
}

impl Mlp {
    /// Builds a network with all parameters zero (see [`super::init`] to initialise them).
    pub fn new(inputs: usize, layers: Vec<LayerSpec>) -> Result<Self, String> {
        if inputs == 0 {
            return Err("a network needs at least one input".into());
        }
        let mut width = inputs;
        let (mut param_at, mut buffer_at) = (Vec::new(), Vec::new());
        let (mut np, mut nb) = (0, 0);
        for (i, layer) in layers.iter().enumerate() {
            width = layer.output_width(width).map_err(|e| format!("layer {i}: {e}"))?;
            if let LayerSpec::BatchNorm { momentum, eps, .. } = *layer {
                if !((0.0..=1.0).contains(&momentum) && eps > 0.0 && eps.is_finite()) {
                    return Err(format!("layer {i}: batch norm needs momentum in [0, 1] and eps > 0"));
                }
            }
            param_at.push(np);
            buffer_at.push(nb);
            np += layer.param_count();
            nb += layer.buffer_count();
        }
        let mut buffers = vec![0.0; nb];
        // Running variance starts at 1, running mean at 0 (PyTorch's initial state).
        for (layer, &at) in layers.iter().zip(&buffer_at) {
            if let LayerSpec::BatchNorm { features, .. } = *layer {
                buffers[at + features..at + 2 * features].fill(1.0);
            }
        }
        // Affine / batch-norm scales start at 1.
        let mut params = vec![0.0; np];
        for (layer, &at) in layers.iter().zip(&param_at) {
            if let LayerSpec::Affine { features } | LayerSpec::BatchNorm { features, .. } = *layer {
                params[at..at + features].fill(1.0);
            }
        }
        let n = layers.len();
        Ok(Self {
            layers,
            param_at,
            buffer_at,
            grads: vec![0.0; np],
            params,
            buffers,
            inputs,
            outputs: width,
            training: true,
            cache: Cache {
                acts: vec![Vec::new(); n + 1],
                bn_xhat: vec![Vec::new(); n],
                bn_inv_std: vec![Vec::new(); n],
                bn_batch_stats: vec![false; n],
                ..Cache::default()
            },
        })
    }

    pub fn layers(&self) -> &[LayerSpec] {
        &self.layers
    }

    pub fn inputs(&self) -> usize {
        self.inputs
    }

    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The parameter range of layer `l`.
    pub fn layer_params(&self, l: usize) -> std::ops::Range<usize> {
        self.param_at[l]..self.param_at[l] + self.layers[l].param_count()
    }

    pub fn zero_grad(&mut self) {
        self.grads.fill(0.0);
    }

    /// Forward pass over `batch` rows of `inputs` values each; keeps what `backward` needs and
    /// returns the `batch × outputs` result.
    pub fn forward(&mut self, x: &[f32], batch: usize) -> &[f32] {
        assert_eq!(x.len(), batch * self.inputs, "forward: input is not batch × inputs");
        let cache = &mut self.cache;
        cache.batch = batch;
        cache.acts[0].clear();
        cache.acts[0].extend_from_slice(x);
        for l in 0..self.layers.len() {
            let (before, after) = cache.acts.split_at_mut(l + 1);
            let (input, output) = (&before[l], &mut after[0]);
            let p = &self.params[self.param_at[l]..];
            match self.layers[l] {
                LayerSpec::Linear { inputs, outputs } => linear_forward(p, inputs, outputs, input, batch, output),
                LayerSpec::Tanh => {
                    output.resize(input.len(), 0.0);
                    (kernels().tanh)(input, output);
                }
                LayerSpec::Relu => {
                    output.clear();
                    output.extend(input.iter().map(|&v| v.max(0.0)));
                }
                LayerSpec::Affine { features } => affine_forward(p, features, input, output),
                LayerSpec::BatchNorm { features, momentum, eps } => {
                    let bufs = &mut self.buffers[self.buffer_at[l]..self.buffer_at[l] + 2 * features];
                    let use_batch = self.training && batch > 1;
                    cache.bn_batch_stats[l] = use_batch;
                    batch_norm_forward(
                        p,
                        bufs,
                        features,
                        momentum,
                        eps,
                        use_batch,
                        input,
                        batch,
                        output,
                        &mut cache.bn_xhat[l],
                        &mut cache.bn_inv_std[l],
                    );
                }
            }
        }
        &cache.acts[self.layers.len()]
    }

    /// As [`Mlp::forward`] but in eval mode: batch norm uses its running statistics and leaves
    /// them alone. For acting during training, where the batch is one observation per env and
    /// must not be normalised by the other envs' observations.
    pub fn forward_eval(&mut self, x: &[f32], batch: usize) -> &[f32] {
        let training = std::mem::replace(&mut self.training, false);
        let _ = self.forward(x, batch);
        self.training = training;
        &self.cache.acts[self.layers.len()]
    }

    /// Inference without touching the cache (so `&self`): batch norm uses its running statistics.
    /// For acting in evaluation and in the viewer.
    pub fn infer(&self, x: &[f32], batch: usize) -> Vec<f32> {
        assert_eq!(x.len(), batch * self.inputs, "infer: input is not batch × inputs");
        let (mut a, mut b) = (x.to_vec(), Vec::new());
        let (mut xhat, mut inv_std) = (Vec::new(), Vec::new());
        for l in 0..self.layers.len() {
            let p = &self.params[self.param_at[l]..];
            match self.layers[l] {
                LayerSpec::Linear { inputs, outputs } => linear_forward(p, inputs, outputs, &a, batch, &mut b),
                LayerSpec::Tanh => {
                    b.resize(a.len(), 0.0);
                    (kernels().tanh)(&a, &mut b);
                }
                LayerSpec::Relu => {
                    b.clear();
                    b.extend(a.iter().map(|&v| v.max(0.0)));
                }
                LayerSpec::Affine { features } => affine_forward(p, features, &a, &mut b),
                LayerSpec::BatchNorm { features, momentum, eps } => {
                    let mut running = self.buffers[self.buffer_at[l]..self.buffer_at[l] + 2 * features].to_vec();
                    batch_norm_forward(
                        p,
                        &mut running,
                        features,
                        momentum,
                        eps,
                        false,
                        &a,
                        batch,
                        &mut b,
                        &mut xhat,
                        &mut inv_std,
                    );
                }
            }
            std::mem::swap(&mut a, &mut b);
        }
        a
    }

    /// Backward pass for the last `forward`: `grad_out` is ∂loss/∂output (`batch × outputs`).
    /// Adds ∂loss/∂params into `grads` (call [`Mlp::zero_grad`] first) and returns ∂loss/∂input.
    pub fn backward(&mut self, grad_out: &[f32]) -> &[f32] {
        self.backward_impl(grad_out, true)
    }

    /// As [`Mlp::backward`], but skips ∂loss/∂input (the training loops never need it, and for
    /// a first linear layer it would cost a third of the backward pass).
    pub fn backward_params(&mut self, grad_out: &[f32]) {
        self.backward_impl(grad_out, false);
    }

    fn backward_impl(&mut self, grad_out: &[f32], input_grad: bool) -> &[f32] {
        let cache = &mut self.cache;
        let batch = cache.batch;
        assert_eq!(grad_out.len(), batch * self.outputs, "backward: gradient is not batch × outputs");
        let mut g = std::mem::take(&mut cache.grad_a);
        let mut next = std::mem::take(&mut cache.grad_b);
        g.clear();
        g.extend_from_slice(grad_out);
        for l in (0..self.layers.len()).rev() {
            let input = &cache.acts[l];
            let output = &cache.acts[l + 1];
            let at = self.param_at[l];
            let n = self.layers[l].param_count();
            let (p, gp) = (&self.params[at..at + n], &mut self.grads[at..at + n]);
            next.clear();
            match self.layers[l] {
                LayerSpec::Linear { inputs, outputs } => {
                    let wt = &mut cache.transposed_w;
                    linear_backward(p, gp, inputs, outputs, input, &g, batch, &mut next, input_grad || l > 0, wt)
                }
                LayerSpec::Tanh => next.extend(g.iter().zip(output).map(|(&d, &y)| d * (1.0 - y * y))),
                LayerSpec::Relu => next.extend(g.iter().zip(input).map(|(&d, &x)| if x > 0.0 { d } else { 0.0 })),
                LayerSpec::Affine { features } => affine_backward(p, gp, features, input, &g, &mut next),
                LayerSpec::BatchNorm { features, .. } => {
                    batch_norm_backward(
                        p,
                        gp,
                        features,
                        cache.bn_batch_stats[l],
                        &cache.bn_xhat[l],
                        &cache.bn_inv_std[l],
                        &g,
                        batch,
                        &mut next,
                    );
                }
            }
            std::mem::swap(&mut g, &mut next);
        }
        cache.grad_a = g;
        cache.grad_b = next;
        &cache.grad_a
    }
}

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

#[allow(clippy::too_many_arguments)] // one kernel, its operands spelled out
fn batch_norm_forward(
    p: &[f32],
    running: &mut [f32],
    features: usize,
    momentum: f32,
    eps: f32,
    use_batch: bool,
    x: &[f32],
    batch: usize,
    y: &mut Vec<f32>,
    xhat: &mut Vec<f32>,
    inv_std: &mut Vec<f32>,
) {
    let (gamma, beta) = (&p[..features], &p[features..2 * features]);
    inv_std.clear();
    xhat.clear();
    y.clear();
    let mut mean = vec![0.0f32; features];
    if use_batch {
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
    } else {
        let (rm, rv) = running.split_at(features);
        mean.copy_from_slice(rm);
        inv_std.extend(rv.iter().map(|&v| 1.0 / (v + eps).sqrt()));
    }
    for row in x.chunks_exact(features) {
        for f in 0..features {
            let h = (row[f] - mean[f]) * inv_std[f];
            xhat.push(h);
            y.push(gamma[f] * h + beta[f]);
        }
    }
}

#[allow(clippy::too_many_arguments)] // one kernel, its operands spelled out
fn batch_norm_backward(
    p: &[f32],
    gp: &mut [f32],
    features: usize,
    batch_stats: bool,
    xhat: &[f32],
    inv_std: &[f32],
    dy: &[f32],
    batch: usize,
    dx: &mut Vec<f32>,
) {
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
            let v = if batch_stats {
                // ∂/∂x of γ·(x − μ_B)/σ_B: the batch mean and variance depend on x too.
                gamma[f] * inv_std[f] * (d[f] - sum_dy[f] / n - h[f] * sum_dy_xhat[f] / n)
            } else {
                gamma[f] * inv_std[f] * d[f]
            };
            dx.push(v);
        }
    }
}
