//! A diagonal Gaussian policy head with a state-independent learned log-std (the study's and
//! CleanRL's): π(a | s) = N(μ(s), diag(exp(log_std))²). The action is not squashed; the
//! environment clips it (its sign picks the motor direction, |a| ≤ 1 scales the torque).

use super::math::exp;
use super::mlp::{LayerSpec, Mlp};
use crate::random::Rng;

/// ½ ln 2π.
pub const HALF_LN_2PI: f32 = 0.918_938_5;

/// A mean network plus a learned log-std vector (one per action dimension).
#[derive(Clone, Debug)]
pub struct GaussianPolicy {
    pub net: Mlp,
    pub log_std: Vec<f32>,
    pub log_std_grad: Vec<f32>,
}

impl GaussianPolicy {
    pub fn new(inputs: usize, layers: Vec<LayerSpec>, init_log_std: f32) -> Result<Self, String> {
        let net = Mlp::new(inputs, layers)?;
        let n = net.outputs();
        Ok(Self { net, log_std: vec![init_log_std; n], log_std_grad: vec![0.0; n] })
    }

    pub fn action_dim(&self) -> usize {
        self.log_std.len()
    }

    pub fn zero_grad(&mut self) {
        self.net.zero_grad();
        self.log_std_grad.fill(0.0);
    }

    /// Draws an action around `mean` into `out`.
    pub fn sample(&self, mean: &[f32], rng: &mut Rng, out: &mut [f32]) {
        for ((o, &m), &ls) in out.iter_mut().zip(mean).zip(&self.log_std) {
            *o = m + exp(ls) * rng.normal() as f32;
        }
    }
}

/// log π(a) = Σ_j −½ ((a_j − μ_j)/σ_j)² − log σ_j − ½ ln 2π.
pub fn log_prob(mean: &[f32], log_std: &[f32], action: &[f32]) -> f32 {
    let mut lp = 0.0;
    for ((&m, &ls), &a) in mean.iter().zip(log_std).zip(action) {
        let z = (a - m) * exp(-ls);
        lp += -0.5 * z * z - ls - HALF_LN_2PI;
    }
    lp
}

/// Adds `scale · ∂ log π(a)/∂μ` to `d_mean` and `scale · ∂ log π(a)/∂ log σ` to `d_log_std`:
/// ∂/∂μ_j = (a_j − μ_j)/σ_j², ∂/∂ log σ_j = ((a_j − μ_j)/σ_j)² − 1.
pub fn log_prob_grad(
    mean: &[f32],
    log_std: &[f32],
    action: &[f32],
    scale: f32,
    d_mean: &mut [f32],
    d_log_std: &mut [f32],
) {
    for j in 0..mean.len() {
        let inv = exp(-log_std[j]);
        let z = (action[j] - mean[j]) * inv;
        d_mean[j] += scale * z * inv;
        d_log_std[j] += scale * (z * z - 1.0);
    }
}

/// Entropy of the diagonal Gaussian: Σ_j log σ_j + ½ + ½ ln 2π (∂/∂ log σ_j = 1).
pub fn entropy(log_std: &[f32]) -> f32 {
    log_std.iter().map(|&ls| ls + 0.5 + HALF_LN_2PI).sum()
}
