//! PPO with GAE (Schulman et al. 2017), read top to bottom: config and presets, then `update` —
//! the core (`actor_critic.rs`) has collected a rollout; GAE → clipped-surrogate epochs over
//! minibatches → metrics.
//!
//! `paper` is the study's code (seed notes §4): 128-128 tanh actor and critic with PyTorch's
//! default init and heads scaled by 0.1, log-std −1, separate Adam optimisers (4e-4 actor,
//! 8e-4 critic), L2 1e-3 on the critic, actor gradient norm clipped to 40, whole episodes until
//! ≥ 2048 steps, 10 epochs of minibatch 64, clip 0.2, observation normalisation clipped to ±5,
//! batch-wide advantage standardisation, no entropy bonus. Unlike the study, a time-limit
//! truncation bootstraps from V(s_T) (`bootstrap_truncation`).
//!
//! `tuned` starts from what is known to work for this env (CleanRL / RL Zoo): 16 envs × 256
//! steps, observation and reward normalisation, clip 0.18, lr 3e-4 annealed to 0,
//! orthogonal init, per-minibatch advantage normalisation, gradient norm 0.5, 64-64 tanh
//! networks. Three changes from those settings make it solve (`docs/LEARNING.md`, *Solving*):
//! γ 0.99 instead of 0.999, a tanh on the mean (bounded actions, so the torque cost has a
//! gradient), and log-std starting at −1 instead of 0. And as screened on fresh seeds against
//! tuned A2C (the changes together, not one by one): the shared hip cost (`Settings::tuned`) and
//! 4 epochs of minibatch 256 instead of 10. On 30 fresh seeds it held both test blocks, in our
//! port and in Gymnasium's env, on 20 and within 120 s on 18 (`docs/solve/README.md`, *PPO with
//! 64-64 networks, 4 epochs and the hip cost*). GAE λ is 0.98, not the recipe's 0.95, since
//! 2026-12-25: on forty fresh seeds run beside 0.95 it held both test blocks within 120 s on 24
//! against 17 (`docs/solve/README.md`, *GAE λ 0.98, a second block*; `{"lambda":0.95}` gives
//! the old preset back). Until
//! 2026-12-24 the preset had 128-128 networks, 10 epochs and no cost: it solved our port on 4 of
//! 5 fresh seeds and Gymnasium's env on none; `{"epochs":10,"actor":{"hidden":[128,128]},
//! "critic":{"hidden":[128,128]},"hip_limit_penalty":null}` gives it back.

use super::actor_critic::{config, ActorCritic, ActorCriticConfig, Learner, Losses, Settings};
use super::metrics::IterationMetrics;
use super::nets::{Activation, NetConfig, Norm};
use super::rollout::standardize;
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::knobs::Knob;
use crate::nn::gaussian::{entropy, log_prob, log_prob_grad};
use crate::nn::math::exp;
use crate::nn::{GaussianPolicy, Init};
use crate::random::Rng;

/// PPO's knobs beyond the shared ones (`actor_critic::KNOBS`), and their ranges.
pub const KNOBS: &[Knob] = &[
    Knob::real("clip", 0.0, 1.0, false, false, "surrogate clip ε"),
    Knob::int("epochs", 1.0, 100.0, "passes over each rollout"),
    Knob::int("minibatch_size", 1.0, 100_000.0, "minibatch size"),
];

/// A PPO run in progress.
pub type Ppo = Learner<PpoConfig>;

config! {
    /// Every setting of PPO (ranges: `actor_critic::KNOBS` and `KNOBS`).
    pub struct PpoConfig, own PpoOwn, knobs KNOBS {
        after whole_episodes {
            /// Passes over each rollout.
            epochs: usize,
            /// Minibatch size.
            minibatch_size: usize,
            /// Surrogate clip ε.
            clip: f32,
        }
        after critic_max_grad_norm {
            /// Standardise advantages per minibatch (CleanRL) instead of once per batch (the study).
            norm_adv_per_minibatch: bool,
        }
        after bootstrap_truncation {}
    }
}

impl PpoConfig {
    /// A minibatch no larger than the smallest rollout (a larger one would silently be the
    /// whole rollout).
    fn check_rules(&self) -> Result<(), String> {
        let rollout = if self.whole_episodes { self.rollout_steps } else { self.num_envs * self.rollout_steps };
        if self.minibatch_size > rollout {
            return Err(format!(
                "minibatch_size: {} is larger than a rollout of {rollout} steps ({}); at most {rollout}",
                self.minibatch_size,
                if self.whole_episodes {
                    format!("rollout_steps {}, whole episodes: the least one", self.rollout_steps)
                } else {
                    format!("num_envs {} × rollout_steps {}", self.num_envs, self.rollout_steps)
                }
            ));
        }
        Ok(())
    }

    /// The study's settings (seed notes §4), with truncation bootstrapped: 128-128 tanh
    /// networks with PyTorch's default init and heads scaled by 0.1, 10 epochs of minibatch 64,
    /// clip 0.2, batch-wide advantage standardisation, no tanh on the mean.
    pub fn paper() -> Self {
        let net = NetConfig {
            hidden: vec![128, 128],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::TorchDefault,
            head_gain: 0.1,
        };
        let own = PpoOwn { epochs: 10, minibatch_size: 64, clip: 0.2, norm_adv_per_minibatch: false };
        Self::from_parts(Settings::paper(net, false), own)
    }

    /// Our preset for learning to walk (see the module docs).
    pub fn tuned() -> Self {
        let shared = Settings { tanh_mean: true, ..Settings::tuned(64, 0.98, 3e-4, 256) };
        Self::from_parts(shared, PpoOwn { epochs: 4, minibatch_size: 256, clip: 0.18, norm_adv_per_minibatch: true })
    }
}

impl ActorCriticConfig for PpoConfig {
    /// GAE, then `epochs` passes of clipped-surrogate minibatch updates; returns the metrics.
    fn update(&self, core: &mut ActorCritic) -> IterationMetrics {
        let started = core.clock.now();
        // --- bootstrap value and GAE ---
        let (mut adv, returns) = core.advantages();
        if !self.norm_adv_per_minibatch {
            standardize(&mut adv);
        }
        core.anneal_learning_rates();

        // --- optimise ---
        let n = core.buffer.len();
        let mb = self.minibatch_size.min(n);
        let mut order: Vec<usize> = (0..n).collect();
        let (mut pg_sum, mut v_sum, mut kl_sum, mut clip_sum, mut batches) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
        let (mut obs_mb, mut act_mb) = (Vec::new(), Vec::new());
        for _ in 0..self.epochs {
            shuffle(&mut order, &mut core.rng);
            let (nets, batch) = (&mut core.nets, &core.buffer);
            for chunk in order.chunks(mb) {
                obs_mb.clear();
                act_mb.clear();
                for &i in chunk {
                    obs_mb.extend_from_slice(&batch.obs[i * OBS_DIM..(i + 1) * OBS_DIM]);
                    act_mb.extend_from_slice(&batch.actions[i * ACT_DIM..(i + 1) * ACT_DIM]);
                }
                let mut adv_mb: Vec<f32> = chunk.iter().map(|&i| adv[i]).collect();
                if self.norm_adv_per_minibatch {
                    standardize(&mut adv_mb);
                }
                // Critic: mean (V − R)² + l2 · Σθ².
                let r_mb: Vec<f32> = chunk.iter().map(|&i| returns[i]).collect();
                v_sum += nets.critic_step(&obs_mb, &r_mb, self.critic_l2, self.critic_max_grad_norm);
                // Actor: the clipped surrogate.
                let old: Vec<f32> = chunk.iter().map(|&i| batch.log_probs[i]).collect();
                let stats = nets.actor_step(self.max_grad_norm, self.min_log_std, |actor| {
                    surrogate_loss(actor, &obs_mb, &act_mb, &old, &adv_mb, self.clip, self.ent_coef)
                });
                pg_sum += stats.policy_loss;
                kl_sum += stats.approx_kl;
                clip_sum += stats.clipfrac;
                batches += 1;
            }
        }

        // --- record metrics ---
        let b = batches as f64;
        let losses = Losses {
            policy_loss: pg_sum / b,
            value_loss: v_sum / b,
            approx_kl: Some(kl_sum / b),
            clipfrac: Some(clip_sum / b),
        };
        core.finish_iteration(started, losses, &returns)
    }
}

/// What one minibatch's surrogate loss measured.
pub struct SurrogateStats {
    /// −mean min(r·A, clip(r, 1 ± ε)·A).
    pub policy_loss: f64,
    /// The minimised objective: `policy_loss − ent_coef · H`.
    pub total: f64,
    /// CleanRL's estimator: mean((r − 1) − log r).
    pub approx_kl: f64,
    /// Share of samples whose ratio left [1 − ε, 1 + ε].
    pub clipfrac: f64,
}

/// PPO's clipped surrogate on a minibatch (`b` rows of `obs` and `actions`, their log-probs under
/// the acting policy, their advantages): computes it and adds its gradient into the policy's
/// gradients (zero them first). The gradient flows only through the unclipped branch when it
/// is the minimum, as autograd does for `min`.
pub fn surrogate_loss(
    policy: &mut GaussianPolicy,
    obs: &[f32],
    actions: &[f32],
    old_log_probs: &[f32],
    adv: &[f32],
    clip: f32,
    ent_coef: f32,
) -> SurrogateStats {
    let b = adv.len();
    let means = policy.net.forward(obs, b).to_vec();
    let mut d_mean = vec![0.0f32; b * ACT_DIM];
    let (mut pg_loss, mut kl, mut clipped_share) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..b {
        let (m, a) = (&means[k * ACT_DIM..(k + 1) * ACT_DIM], &actions[k * ACT_DIM..(k + 1) * ACT_DIM]);
        let log_ratio = log_prob(m, &policy.log_std, a) - old_log_probs[k];
        let ratio = exp(log_ratio);
        kl += ((ratio - 1.0) - log_ratio) as f64 / b as f64;
        if (ratio - 1.0).abs() > clip {
            clipped_share += 1.0 / b as f64;
        }
        let unclipped = ratio * adv[k];
        let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * adv[k];
        pg_loss -= unclipped.min(clipped) as f64 / b as f64;
        if unclipped <= clipped {
            let d_logp = -ratio * adv[k] / b as f32;
            let dm = &mut d_mean[k * ACT_DIM..(k + 1) * ACT_DIM];
            log_prob_grad(m, &policy.log_std, a, d_logp, dm, &mut policy.log_std_grad);
        }
    }
    for g in &mut policy.log_std_grad {
        *g -= ent_coef;
    }
    policy.net.backward_params(&d_mean);
    let total = pg_loss - (ent_coef * entropy(&policy.log_std)) as f64;
    SurrogateStats { policy_loss: pg_loss, total, approx_kl: kl, clipfrac: clipped_share }
}

/// Fisher–Yates with the run's generator.
pub(crate) fn shuffle(v: &mut [usize], rng: &mut Rng) {
    for i in (1..v.len()).rev() {
        let j = (rng.uniform01() * (i + 1) as f64) as usize;
        v.swap(i, j.min(i));
    }
}
