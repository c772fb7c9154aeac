//! The rollout buffer shared by A2C and PPO, and generalised advantage estimation.
//!
//! The buffer is time-major over `envs` parallel environments: entry `t · envs + e` is env e's
//! t-th step of this rollout. Each step keeps whether the episode ended there and how:
//! a fall or leaving the map (`terminated`) has no future, while a time-limit `truncated` step
//! bootstraps from the value of the observation it stopped at — unlike the study, which treated
//! the 1600-step limit as a fall.

/// One rollout's transitions.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RolloutBuffer {
    pub envs: usize,
    pub obs_dim: usize,
    pub act_dim: usize,
    /// Normalised observations s_t, `len × obs_dim`.
    #[serde(with = "crate::b64::f32s")]
    pub obs: Vec<f32>,
    /// Actions a_t as sampled (before the env clips them), `len × act_dim`.
    #[serde(with = "crate::b64::f32s")]
    pub actions: Vec<f32>,
    /// log π(a_t | s_t) under the policy that acted.
    #[serde(with = "crate::b64::f32s")]
    pub log_probs: Vec<f32>,
    /// Rewards as the learner sees them (scaled, if reward scaling is on).
    #[serde(with = "crate::b64::f32s")]
    pub rewards: Vec<f32>,
    /// V(s_t) under the critic that acted (PPO fills in a whole rollout in one batched pass).
    /// Not in a checkpoint: until the update fills them in they are placeholders (NaN).
    #[serde(skip)]
    pub values: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    /// V(s_T) of the observation a truncated episode stopped at (0 elsewhere).
    #[serde(with = "crate::b64::f32s")]
    pub truncation_values: Vec<f32>,
}

impl RolloutBuffer {
    pub fn new(envs: usize, obs_dim: usize, act_dim: usize) -> Self {
        Self { envs, obs_dim, act_dim, ..Self::default() }
    }

    /// Steps stored (over all envs).
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    pub fn clear(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.log_probs.clear();
        self.rewards.clear();
        self.values.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.truncation_values.clear();
    }

    #[allow(clippy::too_many_arguments)] // one transition, its fields spelled out
    pub fn push(
        &mut self,
        obs: &[f32],
        action: &[f32],
        log_prob: f32,
        reward: f32,
        value: f32,
        terminated: bool,
        truncated: bool,
        truncation_value: f32,
    ) {
        self.obs.extend_from_slice(obs);
        self.actions.extend_from_slice(action);
        self.log_probs.push(log_prob);
        self.rewards.push(reward);
        self.values.push(value);
        self.terminated.push(terminated);
        self.truncated.push(truncated);
        self.truncation_values.push(if truncated { truncation_value } else { 0.0 });
    }
}

/// GAE(γ, λ) advantages and value targets (`returns = advantages + values`, the TD(λ) return).
///
/// `last_values[e]` is V of env e's current observation, used when the buffer stops mid-episode.
/// With `bootstrap_truncation` false, a truncated step is treated as terminal (the study's way).
/// δ_t = r_t + γ·V_next − V_t with V_next = 0 after a termination, V(s_T) after a truncation,
/// V(s_{t+1}) otherwise; A_t = δ_t + γλ·A_{t+1} within an episode.
pub fn compute_gae(
    buf: &RolloutBuffer,
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
    bootstrap_truncation: bool,
) -> (Vec<f32>, Vec<f32>) {
    let (n, envs) = (buf.len(), buf.envs);
    assert_eq!(n % envs, 0, "rollout holds a whole number of steps per env");
    assert_eq!(last_values.len(), envs);
    let steps = n / envs;
    let mut adv = vec![0.0f32; n];
    for (e, &last_value) in last_values.iter().enumerate() {
        let mut next_adv = 0.0f32;
        let mut next_value = last_value;
        for t in (0..steps).rev() {
            let i = t * envs + e;
            let ended = buf.terminated[i] || buf.truncated[i];
            let v_next = if buf.terminated[i] {
                0.0
            } else if buf.truncated[i] {
                if bootstrap_truncation {
                    buf.truncation_values[i]
                } else {
                    0.0
                }
            } else {
                next_value
            };
            let carry = if ended { 0.0 } else { next_adv };
            let delta = buf.rewards[i] + gamma * v_next - buf.values[i];
            adv[i] = delta + gamma * lambda * carry;
            next_adv = adv[i];
            next_value = buf.values[i];
        }
    }
    let returns = adv.iter().zip(&buf.values).map(|(a, v)| a + v).collect();
    (adv, returns)
}

/// The weight (γλ)^l that GAE gives the TD error l steps ahead, for l = 0..n: what λ means.
pub fn gae_weights(gamma: f64, lambda: f64, n: usize) -> Vec<f32> {
    (0..n).map(|l| (gamma * lambda).powi(l as i32) as f32).collect()
}

/// Standardises in place: (x − mean) / (std + 1e-8), with the unbiased std (as `torch.std`).
pub fn standardize(x: &mut [f32]) {
    let n = x.len();
    if n < 2 {
        return;
    }
    let mean = x.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
    let var = x.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    for v in x.iter_mut() {
        *v = ((*v as f64 - mean) / (std + 1e-8)) as f32;
    }
}

/// 1 − Var(returns − values) / Var(returns): how much of the return the critic explains.
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = returns.len() as f64;
    if n < 2.0 {
        return f64::NAN;
    }
    let mean = |it: &mut dyn Iterator<Item = f64>| it.sum::<f64>() / n;
    let mr = mean(&mut returns.iter().map(|&r| r as f64));
    let var_r = mean(&mut returns.iter().map(|&r| (r as f64 - mr).powi(2)));
    let diff: Vec<f64> = returns.iter().zip(values).map(|(&r, &v)| r as f64 - v as f64).collect();
    let md = diff.iter().sum::<f64>() / n;
    let var_d = diff.iter().map(|d| (d - md).powi(2)).sum::<f64>() / n;
    if var_r == 0.0 {
        f64::NAN
    } else {
        1.0 - var_d / var_r
    }
}
