//! A small separable CMA-ES (Ros & Hansen 2008: diagonal covariance), used to re-tune the
//! heuristic controller's constants. Deterministic for a seed; the caller evaluates each
//! generation's candidates however it likes (the CLI uses both cores).

use crate::random::Rng;

/// Maximises `fitness` over real vectors.
pub struct SepCmaEs {
    pub mean: Vec<f64>,
    sigma: f64,
    /// Per-coordinate scale (the diagonal covariance is `(sigma · scale_i)² · c_i`).
    scale: Vec<f64>,
    c: Vec<f64>,
    p_sigma: Vec<f64>,
    p_c: Vec<f64>,
    pub lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mu_eff: f64,
    rng: Rng,
    generation: usize,
}

impl SepCmaEs {
    /// `x0` is the start, `scale` the initial step per coordinate, `lambda` the population.
    pub fn new(x0: Vec<f64>, scale: Vec<f64>, lambda: usize, seed: u64) -> Self {
        let n = x0.len();
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu).map(|i| ((mu as f64 + 0.5).ln() - ((i + 1) as f64).ln()).max(0.0)).collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mu_eff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        Self {
            mean: x0,
            sigma: 1.0,
            scale,
            c: vec![1.0; n],
            p_sigma: vec![0.0; n],
            p_c: vec![0.0; n],
            lambda,
            mu,
            weights,
            mu_eff,
            rng: Rng::new(seed),
            generation: 0,
        }
    }

    /// Draws a generation: `(z, x)` pairs, `x = mean + sigma · scale · sqrt(c) · z`.
    pub fn ask(&mut self) -> Vec<(Vec<f64>, Vec<f64>)> {
        let n = self.mean.len();
        (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n).map(|_| self.rng.normal()).collect();
                let x = (0..n).map(|i| self.mean[i] + self.sigma * self.scale[i] * self.c[i].sqrt() * z[i]).collect();
                (z, x)
            })
            .collect()
    }

    /// Updates the distribution from a generation and its fitness (higher is better).
    #[allow(clippy::needless_range_loop)] // per-coordinate updates of five parallel vectors read best indexed
    pub fn tell(&mut self, samples: &[(Vec<f64>, Vec<f64>)], fitness: &[f64]) {
        let n = self.mean.len() as f64;
        let mut order: Vec<usize> = (0..samples.len()).collect();
        order.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]));
        let dim = self.mean.len();
        // Weighted mean of the best mu, in z-space.
        let mut zw = vec![0.0; dim];
        for (k, &idx) in order.iter().take(self.mu).enumerate() {
            for i in 0..dim {
                zw[i] += self.weights[k] * samples[idx].0[i];
            }
        }
        let (mu_eff, c_sigma) = (self.mu_eff, (self.mu_eff + 2.0) / (n + self.mu_eff + 5.0));
        let d_sigma = 1.0 + 2.0 * (((mu_eff - 1.0) / (n + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = 4.0 / (n + 4.0);
        // sep-CMA learning rates: the full-covariance rates scaled up by (n + 2) / 3.
        let sep = (n + 2.0) / 3.0;
        let c_1 = (sep * 2.0 / ((n + 1.3).powi(2) + mu_eff)).min(0.9);
        let c_mu = (sep * 2.0 * (mu_eff - 2.0 + 1.0 / mu_eff) / ((n + 2.0).powi(2) + mu_eff)).clamp(0.0, 1.0 - c_1);
        for i in 0..dim {
            let sd = self.c[i].sqrt();
            self.mean[i] += self.sigma * self.scale[i] * sd * zw[i];
            self.p_sigma[i] = (1.0 - c_sigma) * self.p_sigma[i] + (c_sigma * (2.0 - c_sigma) * mu_eff).sqrt() * zw[i];
            self.p_c[i] = (1.0 - c_c) * self.p_c[i] + (c_c * (2.0 - c_c) * mu_eff).sqrt() * sd * zw[i];
            let rank_mu: f64 = order
                .iter()
                .take(self.mu)
                .enumerate()
                .map(|(k, &idx)| self.weights[k] * samples[idx].0[i].powi(2))
                .sum();
            self.c[i] = (1.0 - c_1 - c_mu) * self.c[i] + c_1 * self.p_c[i].powi(2) + c_mu * self.c[i] * rank_mu;
        }
        let norm = self.p_sigma.iter().map(|p| p * p).sum::<f64>().sqrt();
        let chi_n = n.sqrt() * (1.0 - 1.0 / (4.0 * n) + 1.0 / (21.0 * n * n));
        self.sigma *= ((c_sigma / d_sigma) * (norm / chi_n - 1.0)).exp();
        self.generation += 1;
    }

    pub fn sigma(&self) -> f64 {
        self.sigma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_maximum_of_a_scaled_quadratic() {
        let target = [1.0, -2.0, 0.5, 3.0];
        let f = |x: &[f64]| {
            -x.iter().zip(&target).enumerate().map(|(i, (a, b))| (i + 1) as f64 * (a - b).powi(2)).sum::<f64>()
        };
        let mut es = SepCmaEs::new(vec![0.0; 4], vec![1.0; 4], 12, 1);
        for _ in 0..150 {
            let gen = es.ask();
            let fit: Vec<f64> = gen.iter().map(|(_, x)| f(x)).collect();
            es.tell(&gen, &fit);
        }
        for (m, t) in es.mean.iter().zip(&target) {
            assert!((m - t).abs() < 1e-3, "{:?}", es.mean);
        }
    }
}
