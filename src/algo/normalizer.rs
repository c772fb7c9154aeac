//! Running normalisers: observations (the study's `ZFilter`, CleanRL's `NormalizeObservation`)
//! and rewards (CleanRL's `NormalizeReward`: scale by the running std of the discounted return).

use serde::{Deserialize, Serialize};

/// Running mean and variance (Chan et al.'s parallel Welford update), in f64.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub count: f64,
    pub mean: Vec<f64>,
    /// Sum of squared deviations from the mean (M2).
    pub m2: Vec<f64>,
}

impl RunningMeanStd {
    pub fn new(dim: usize) -> Self {
        Self { count: 0.0, mean: vec![0.0; dim], m2: vec![0.0; dim] }
    }

    pub fn update<T: Copy + Into<f64>>(&mut self, x: &[T]) {
        self.count += 1.0;
        for ((m, s), &v) in self.mean.iter_mut().zip(&mut self.m2).zip(x) {
            let v: f64 = v.into();
            let d = v - *m;
            *m += d / self.count;
            *s += d * (v - *m);
        }
    }

    /// Unbiased variance; 1 until two samples have been seen (so the first observations pass
    /// through centred but unscaled).
    pub fn var(&self, i: usize) -> f64 {
        if self.count < 2.0 {
            1.0
        } else {
            self.m2[i] / (self.count - 1.0)
        }
    }
}

/// Observation normaliser: `clip((x − μ) / (σ + 1e-8), ±clip)`, updated with every observation
/// it normalises while `frozen` is false.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsNormalizer {
    pub stats: RunningMeanStd,
    pub clip: f32,
    pub frozen: bool,
}

impl ObsNormalizer {
    pub fn new(dim: usize, clip: f32) -> Self {
        Self { stats: RunningMeanStd::new(dim), clip, frozen: false }
    }

    /// Updates the statistics with `x` (unless frozen), then normalises it into `out`.
    pub fn observe(&mut self, x: &[f32], out: &mut [f32]) {
        if !self.frozen {
            self.stats.update(x);
        }
        self.normalize(x, out);
    }

    /// Normalises without updating (evaluation, the viewer).
    pub fn normalize(&self, x: &[f32], out: &mut [f32]) {
        for (i, (o, &v)) in out.iter_mut().zip(x).enumerate() {
            let std = self.stats.var(i).sqrt();
            let z = (v as f64 - self.stats.mean[i]) / (std + 1e-8);
            *o = (z as f32).clamp(-self.clip, self.clip);
        }
    }
}

/// Reward scaling by the running std of each env's discounted return (no centring), clipped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    pub stats: RunningMeanStd,
    pub gamma: f64,
    pub clip: f32,
    /// The discounted return so far, per env.
    returns: Vec<f64>,
}

impl RewardScaler {
    pub fn new(envs: usize, gamma: f64, clip: f32) -> Self {
        Self { stats: RunningMeanStd::new(1), gamma, clip, returns: vec![0.0; envs] }
    }

    /// Scales env `e`'s reward; `done` ends its episode (the discounted return restarts).
    pub fn scale(&mut self, e: usize, reward: f64, done: bool) -> f32 {
        self.returns[e] = self.returns[e] * self.gamma + reward;
        self.stats.update(&[self.returns[e]]);
        let std = (self.stats.var(0) + 1e-8).sqrt();
        if done {
            self.returns[e] = 0.0;
        }
        ((reward / std) as f32).clamp(-self.clip, self.clip)
    }
}
