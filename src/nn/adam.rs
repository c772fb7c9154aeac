//! Adam (PyTorch's formulation), an L2 penalty as the study adds it to the loss, and
//! gradient-norm clipping (PyTorch's `clip_grad_norm_`).

use super::math::flush;
use crate::par;
use serde::{Deserialize, Serialize};

/// Below this many parameters an update runs on one thread.
const MIN_PARALLEL_PARAMS: usize = 8192;

/// Adam over one flat parameter vector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    pub lr: f32,
    pub beta1: f32,
    pub beta2: f32,
    pub eps: f32,
    /// Steps taken.
    t: u32,
    /// β₁ᵗ and β₂ᵗ as running products (plain multiplications: the same bits on every
    /// platform, where `powi` would be a call into a platform runtime).
    beta1_t: f64,
    beta2_t: f64,
    #[serde(with = "crate::b64::f32s")]
    m: Vec<f32>,
    #[serde(with = "crate::b64::f32s")]
    v: Vec<f32>,
}

impl Adam {
    /// PyTorch's defaults: β = (0.9, 0.999), ε = 1e-8.
    pub fn new(len: usize, lr: f32) -> Self {
        Self {
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            t: 0,
            beta1_t: 1.0,
            beta2_t: 1.0,
            m: vec![0.0; len],
            v: vec![0.0; len],
        }
    }

    pub fn steps(&self) -> u32 {
        self.t
    }

    /// One update: `params −= lr · m̂ / (√v̂ + ε)`, with PyTorch's order of operations; a
    /// parameter that would be subnormal is flushed to zero ([`flush`](super::math::flush)):
    /// it is an operand of every matrix product. The moments, used only here, are not.
    pub fn step(&mut self, params: &mut [f32], grads: &[f32]) {
        assert_eq!(params.len(), self.m.len(), "Adam: parameter count changed");
        assert_eq!(grads.len(), self.m.len(), "Adam: gradient count differs from parameters");
        self.t += 1;
        self.beta1_t *= self.beta1 as f64;
        self.beta2_t *= self.beta2 as f64;
        let bias1 = 1.0 - self.beta1_t;
        let bias2 = 1.0 - self.beta2_t;
        let step_size = (self.lr as f64 / bias1) as f32;
        let bias2_sqrt = bias2.sqrt() as f32;
        let (b1, b2, eps) = (self.beta1, self.beta2, self.eps);
        // Each parameter's update reads only its own gradient and moments, so slices of them go
        // to the threads (`crate::par`) with the same bits as one loop.
        let update = |params: &mut [f32], grads: &[f32], m: &mut [f32], v: &mut [f32]| {
            // The loop is bound by its divisions. Once β₂ᵗ is too small to move 1 − β₂ᵗ in f32
            // (t ≳ 16,600 at β₂ = 0.999), the first one divides by exactly 1, which changes
            // nothing: dropping it then gives the same bits, faster.
            if bias2_sqrt == 1.0 {
                for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(m).zip(v) {
                    *m = b1 * *m + (1.0 - b1) * g;
                    *v = b2 * *v + (1.0 - b2) * g * g;
                    let denom = v.sqrt() + eps;
                    *p = flush(*p - step_size * (*m / denom));
                }
                return;
            }
            for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(m).zip(v) {
                *m = b1 * *m + (1.0 - b1) * g;
                *v = b2 * *v + (1.0 - b2) * g * g;
                let denom = v.sqrt() / bias2_sqrt + eps;
                *p = flush(*p - step_size * (*m / denom));
            }
        };
        let cuts = par::row_blocks(params.len(), params.len(), MIN_PARALLEL_PARAMS, 64);
        if cuts.len() <= 2 {
            return update(params, grads, &mut self.m, &mut self.v);
        }
        let mut parts = Vec::with_capacity(cuts.len() - 1);
        let (mut p, mut m, mut v) = (params, &mut self.m[..], &mut self.v[..]);
        for w in cuts.windows(2) {
            let len = w[1] - w[0];
            let (p0, p1) = p.split_at_mut(len);
            let (m0, m1) = m.split_at_mut(len);
            let (v0, v1) = v.split_at_mut(len);
            parts.push((p0, &grads[w[0]..w[1]], m0, v0));
            (p, m, v) = (p1, m1, v1);
        }
        par::map_mut(&mut parts, |_, (p, g, m, v)| update(p, g, m, v));
    }
}

/// Adds the gradient of `coef · Σ θ²` (the study's `l2_reg` on the critic) to `grads`.
pub fn add_l2(grads: &mut [f32], params: &[f32], coef: f32) {
    for (g, &p) in grads.iter_mut().zip(params) {
        *g += 2.0 * coef * p;
    }
}

/// `coef · Σ θ²`, for reporting the penalised loss.
pub fn l2_penalty(params: &[f32], coef: f32) -> f32 {
    coef * params.iter().map(|&p| (p as f64) * (p as f64)).sum::<f64>() as f32
}

/// Scales the gradients in place so their joint L2 norm is at most `max_norm` (PyTorch:
/// coefficient `max_norm / (norm + 1e-6)`, applied only when below 1). Returns the norm when it
/// clipped, `None` when the norm was within the limit.
///
/// The norm is the square root of a sequential f64 sum of squares, a fixed order that every
/// build repeats bit for bit. That sum is one long dependency chain (a quarter of the actor's
/// update time in PPO `paper`), and its exact bits matter only when clipping, since they set the
/// coefficient. So a 16-lane sum comes first, and it decides alone when it puts the norm
/// clearly below the limit: both sums are within n·2⁻⁵³ (relative) of the true one, far inside
/// the 10⁻⁶ margin, so the sequential sum would not have clipped either, and the result is the
/// same bits as always taking the sequential path ([`clip_grad_norm_sequential`], tested).
pub fn clip_grad_norm(grads: &mut [&mut [f32]], max_norm: f32) -> Option<f32> {
    let fast = grads.iter().map(|g| sum_squares_lanes(g)).sum::<f64>().sqrt();
    let margin = 1e-6;
    if fast * (1.0 + margin) + 1e-6 * (1.0 + margin) < max_norm as f64 * (1.0 - margin) {
        return None;
    }
    clip_grad_norm_sequential(grads, max_norm)
}

/// [`clip_grad_norm`] always through the sequential sum: the definition it must match.
pub fn clip_grad_norm_sequential(grads: &mut [&mut [f32]], max_norm: f32) -> Option<f32> {
    let sq: f64 = grads.iter().flat_map(|g| g.iter()).map(|&g| (g as f64) * (g as f64)).sum();
    let norm = sq.sqrt() as f32;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        grads.iter_mut().for_each(|g| g.iter_mut().for_each(|v| *v *= coef));
        Some(norm)
    } else {
        None
    }
}

/// Σ g² in f64, in 16 interleaved lanes (independent chains the compiler keeps in vector
/// registers); for deciding, not for bits.
fn sum_squares_lanes(g: &[f32]) -> f64 {
    const L: usize = 16;
    let mut acc = [0.0f64; L];
    let chunks = g.chunks_exact(L);
    let tail: f64 = chunks.remainder().iter().map(|&v| (v as f64) * (v as f64)).sum();
    for c in chunks {
        for (a, &v) in acc.iter_mut().zip(c) {
            *a += (v as f64) * (v as f64);
        }
    }
    acc.iter().sum::<f64>() + tail
}
