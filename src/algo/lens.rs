//! The λ lens: what GAE's λ does to the advantages an actor-critic learns from, shown on one
//! rollout the run really collected (the page's *λ lens*).
//!
//! A [`GaeBatch`] is the part of a rollout GAE reads — rewards (as the learner saw them), the
//! critic's values V(s_t), where episodes fell or hit the time limit, and the bootstrap values
//! — with the γ, λ and truncation rule of the run. From it, with the same [`compute_gae`] the
//! trainer uses:
//! - [`GaeBatch::stretch`]: one env's stretch over time — r_t, V(s_t), the TD error δ_t, and the
//!   advantage Â_t at the run's λ, at any other λ, at λ = 0 (one-step TD) and at λ = 1;
//! - [`GaeBatch::sweep`]: over the whole batch, for λ across [0, 1], the variance of the
//!   advantages and their correlation with λ = 1's, the Monte-Carlo return's advantage
//!   G_t − V(s_t) (bootstrapped only where the rollout stops mid-episode): the bias–variance
//!   trade-off made visible. λ = 1 has correlation 1 by definition; a poor critic makes small λ
//!   disagree with it (bias), while large λ carries every future reward's noise (variance).

use serde::{Deserialize, Serialize};

use super::rollout::{compute_gae, RolloutBuffer};

/// What GAE reads of one collected rollout, time-major over `envs` as in [`RolloutBuffer`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GaeBatch {
    /// The iteration that collected it.
    pub iteration: u64,
    pub envs: usize,
    pub gamma: f32,
    /// The run's λ when it was collected.
    pub lambda: f32,
    pub bootstrap_truncation: bool,
    /// Rewards as the learner saw them (scaled, if the preset scales rewards).
    #[serde(with = "crate::b64::f32s")]
    pub rewards: Vec<f32>,
    /// V(s_t) under the critic that acted.
    #[serde(with = "crate::b64::f32s")]
    pub values: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// V(s_T) where a truncated episode stopped (0 elsewhere).
    #[serde(with = "crate::b64::f32s")]
    pub truncation_values: Vec<f32>,
    /// V of each env's observation after the rollout (the bootstrap where it stops mid-episode).
    #[serde(with = "crate::b64::f32s")]
    pub last_values: Vec<f32>,
}

/// One env's stretch of a batch over time, every series the same length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stretch {
    pub rewards: Vec<f32>,
    pub values: Vec<f32>,
    /// δ_t = r_t + γ·V_next − V(s_t): the advantage at λ = 0.
    pub td_errors: Vec<f32>,
    /// Â_t at the run's λ.
    pub at_run: Vec<f32>,
    /// Â_t at the λ asked for.
    pub at_lambda: Vec<f32>,
    /// Â_t at λ = 1: the Monte-Carlo return minus V(s_t).
    pub monte_carlo: Vec<f32>,
    /// Where an episode ended after the step (a fall or the time limit).
    pub ended: Vec<bool>,
}

/// The batch's advantages at one λ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LensPoint {
    pub lambda: f32,
    /// Their variance over the batch.
    pub variance: f64,
    /// Their (Pearson) correlation with λ = 1's; NaN if either is constant.
    pub correlation: f64,
}

impl GaeBatch {
    /// The batch GAE is about to read: `buf` with its values filled in, the bootstrap values
    /// and the run's rule.
    pub fn of_rollout(
        buf: &RolloutBuffer,
        last_values: &[f32],
        gamma: f32,
        lambda: f32,
        bootstrap_truncation: bool,
        iteration: u64,
    ) -> Self {
        Self {
            iteration,
            envs: buf.envs,
            gamma,
            lambda,
            bootstrap_truncation,
            rewards: buf.rewards.clone(),
            values: buf.values.clone(),
            terminated: buf.terminated.clone(),
            truncated: buf.truncated.clone(),
            truncation_values: buf.truncation_values.clone(),
            last_values: last_values.to_vec(),
        }
    }

    /// Steps per env.
    pub fn steps(&self) -> usize {
        self.rewards.len() / self.envs.max(1)
    }

    /// Refuses a batch whose arrays do not fit together (one read from a file or a message).
    pub fn validate(&self) -> Result<(), String> {
        let n = self.rewards.len();
        if self.envs == 0 || n % self.envs != 0 {
            return Err(format!("λ lens batch: {n} steps is not a whole number of steps for {} envs", self.envs));
        }
        let lens = [
            ("values", self.values.len()),
            ("terminated", self.terminated.len()),
            ("truncated", self.truncated.len()),
            ("truncation_values", self.truncation_values.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(format!("λ lens batch: {name} has {len} entries for {n} rewards"));
            }
        }
        if self.last_values.len() != self.envs {
            return Err(format!(
                "λ lens batch: last_values has {} entries for {} envs",
                self.last_values.len(),
                self.envs
            ));
        }
        for (what, x) in [("gamma", self.gamma), ("lambda", self.lambda)] {
            if !(0.0..=1.0).contains(&x) {
                return Err(format!("λ lens batch: {what} must be in [0, 1], got {x}"));
            }
        }
        Ok(())
    }

    /// GAE's advantages for the whole batch at `lambda` (time-major), by the trainer's own code.
    pub fn advantages(&self, lambda: f32) -> Vec<f32> {
        let buf = RolloutBuffer {
            envs: self.envs,
            rewards: self.rewards.clone(),
            values: self.values.clone(),
            terminated: self.terminated.clone(),
            truncated: self.truncated.clone(),
            truncation_values: self.truncation_values.clone(),
            ..RolloutBuffer::default()
        };
        compute_gae(&buf, &self.last_values, self.gamma, lambda, self.bootstrap_truncation).0
    }

    /// Env `env`'s stretch over time, with the advantages at `lambda` beside the run's.
    pub fn stretch(&self, env: usize, lambda: f32) -> Stretch {
        let env = env.min(self.envs.saturating_sub(1));
        let pick = |all: &[f32]| -> Vec<f32> { all.iter().skip(env).step_by(self.envs.max(1)).copied().collect() };
        let pick_bool =
            |all: &[bool]| -> Vec<bool> { all.iter().skip(env).step_by(self.envs.max(1)).copied().collect() };
        let ended = pick_bool(&self.terminated).iter().zip(pick_bool(&self.truncated)).map(|(a, b)| *a || b).collect();
        Stretch {
            rewards: pick(&self.rewards),
            values: pick(&self.values),
            td_errors: pick(&self.advantages(0.0)),
            at_run: pick(&self.advantages(self.lambda)),
            at_lambda: pick(&self.advantages(lambda)),
            monte_carlo: pick(&self.advantages(1.0)),
            ended,
        }
    }

    /// The variance of the batch's advantages and their correlation with λ = 1's, at each of
    /// `lambdas`.
    pub fn sweep(&self, lambdas: &[f32]) -> Vec<LensPoint> {
        let mc = self.advantages(1.0);
        lambdas
            .iter()
            .map(|&lambda| {
                let a = self.advantages(lambda);
                LensPoint { lambda, variance: variance(&a), correlation: correlation(&a, &mc) }
            })
            .collect()
    }
}

fn mean(x: &[f32]) -> f64 {
    x.iter().map(|&v| v as f64).sum::<f64>() / x.len().max(1) as f64
}

/// The population variance.
fn variance(x: &[f32]) -> f64 {
    let m = mean(x);
    x.iter().map(|&v| (v as f64 - m).powi(2)).sum::<f64>() / x.len().max(1) as f64
}

/// Pearson's correlation; NaN when either side is constant.
fn correlation(x: &[f32], y: &[f32]) -> f64 {
    let (mx, my) = (mean(x), mean(y));
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (&a, &b) in x.iter().zip(y) {
        let (dx, dy) = (a as f64 - mx, b as f64 - my);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        f64::NAN
    } else {
        sxy / (sxx * syy).sqrt()
    }
}
