//! Adam (PyTorch's formulation), an L2 penalty as the study adds it to the loss, and
//! gradient-norm clipping (PyTorch's `clip_grad_norm_`).

use serde::{Deserialize, Serialize};

/// Adam over one flat parameter vector.
#[derive(Clone, Debug, Serialize, Deserialize)]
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
    m: Vec<f32>,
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

    /// One update: `params −= lr · m̂ / (√v̂ + ε)`, with PyTorch's order of operations.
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
        for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(&mut self.m).zip(&mut self.v) {
            *m = b1 * *m + (1.0 - b1) * g;
            *v = b2 * *v + (1.0 - b2) * g * g;
            let denom = v.sqrt() / bias2_sqrt + eps;
            *p -= step_size * (*m / denom);
        }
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
/// coefficient `max_norm / (norm + 1e-6)`, applied only when below 1). Returns the norm before
/// clipping.
pub fn clip_grad_norm(grads: &mut [&mut [f32]], max_norm: f32) -> f32 {
    let sq: f64 = grads.iter().flat_map(|g| g.iter()).map(|&g| (g as f64) * (g as f64)).sum();
    let norm = sq.sqrt() as f32;
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        grads.iter_mut().for_each(|g| g.iter_mut().for_each(|v| *v *= coef));
    }
    norm
}
