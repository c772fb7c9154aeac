//! A2C with GAE (Mnih et al. 2016, advantages by Schulman et al. 2016), read top to bottom:
//! config and presets, then `update` — the core (`actor_critic.rs`) has collected a rollout;
//! GAE → one critic step and one actor step on the whole batch → metrics.
//!
//! `paper` is the study's code (seed notes §3): actor 24→200→BN→ReLU→128→BN→ReLU→4→tanh, where
//! "BN" is `BatchNorm1d` stuck in eval mode, i.e. a learned affine map (`Norm::Affine`); the critic
//! has the same trunk and a linear head; N(0, 0.1) init everywhere; log-std −1; Adam 4e-4 actor,
//! 8e-4 critic; L2 1e-3 on the critic; actor gradient norm clipped to 40; whole episodes until
//! ≥ 2048 steps; observation normalisation clipped to ±5; advantages standardised per batch; no
//! entropy bonus. Unlike the study, a time-limit truncation bootstraps from V(s_T).
//!
//! `tuned` follows RL Zoo's A2C for this env: 16 envs × 8 steps, λ 0.9, γ 0.99, observation and
//! reward normalisation, gradient norm 0.5, lr annealed, orthogonal init (Adam stands in for
//! RMSprop; there is no gSDE). Ours, shared with PPO's `tuned` (`Settings::tuned`): the learner
//! pays 0.05 a step for each hip at one of its limits (`hip_limit_penalty`), which keeps the gaits
//! off the stops that Box2D's limits do not have (`docs/solve/README.md`, *A cost on a hip at its
//! limit*). From the evening of 2026-12-23 to
//! 2026-12-24 the preset also paid as much for each knee at one of its limits; on ten more fresh
//! seeds it did no better than the hip cost alone, so it went back out (*The knee cost again*).
//! `{"knee_limit_penalty": 0.05}` gives that preset back; `{"hip_limit_penalty": null}` the one
//! before either cost.

use super::actor_critic::{config, ActorCritic, ActorCriticConfig, Learner, Losses, Settings};
use super::metrics::IterationMetrics;
use super::nets::{Activation, NetConfig, Norm};
use super::rollout::standardize;
use crate::env::bipedal_walker::ACT_DIM;
use crate::knobs::Knob;
use crate::nn::gaussian::{entropy, log_prob, log_prob_grad};
use crate::nn::{GaussianPolicy, Init};

/// A2C's knobs beyond the shared ones (`actor_critic::KNOBS`): none.
pub const KNOBS: &[Knob] = &[];

/// An A2C run in progress.
pub type A2c = Learner<A2cConfig>;

config! {
    /// Every setting of A2C (ranges: `actor_critic::KNOBS`).
    pub struct A2cConfig, own A2cOwn, knobs KNOBS {
        after whole_episodes {}
        after critic_max_grad_norm {}
        after bootstrap_truncation {
            /// Standardise advantages over the batch (the study does; RL Zoo's A2C does not).
            normalize_advantage: bool,
        }
    }
}

impl A2cConfig {
    /// A2C has no rules between its knobs beyond the shared ones.
    fn check_rules(&self) -> Result<(), String> {
        Ok(())
    }

    /// The study's settings (seed notes §3), with truncation bootstrapped: the 200-Affine-ReLU-
    /// 128-Affine-ReLU trunk with N(0, 0.1) init for both networks, one step of each per
    /// rollout, advantages standardised per batch, a tanh on the mean.
    pub fn paper() -> Self {
        let net = NetConfig {
            hidden: vec![200, 128],
            activation: Activation::Relu,
            norm: Norm::Affine,
            init: Init::Normal,
            head_gain: 1.0,
        };
        Self::from_parts(Settings::paper(net, true), A2cOwn { normalize_advantage: true })
    }

    /// Our preset for learning to walk (see the module docs).
    pub fn tuned() -> Self {
        Self::from_parts(Settings::tuned(64, 0.9, 7e-4, 8), A2cOwn { normalize_advantage: false })
    }
}

impl ActorCriticConfig for A2cConfig {
    /// GAE, then one critic step and one actor step on the whole batch; returns the metrics.
    fn update(&self, core: &mut ActorCritic) -> IterationMetrics {
        let started = core.clock.now();
        // --- bootstrap value and GAE ---
        let (mut adv, returns) = core.advantages();
        if self.normalize_advantage {
            standardize(&mut adv);
        }
        core.anneal_learning_rates();

        // --- critic: one step on mean (V − R)² + l2 · Σθ² ---
        let (nets, batch) = (&mut core.nets, &core.buffer);
        let value_loss = nets.critic_step(&batch.obs, &returns, self.critic_l2, self.critic_max_grad_norm);

        // --- actor: one step on −mean(log π(a|s) · A) − ent_coef · H ---
        let (policy_loss, _) = nets.actor_step(self.max_grad_norm, self.min_log_std, |actor| {
            policy_gradient_loss(actor, &batch.obs, &batch.actions, &adv, self.ent_coef)
        });

        // --- record metrics ---
        let losses = Losses { policy_loss, value_loss, approx_kl: None, clipfrac: None };
        core.finish_iteration(started, losses, &returns)
    }
}

/// The policy-gradient loss −mean(log π(a|s) · A) − ent_coef · H on a batch: returns
/// (that loss without the entropy term, the full objective) and adds the objective's gradient
/// into the policy's gradients (zero them first).
pub fn policy_gradient_loss(
    policy: &mut GaussianPolicy,
    obs: &[f32],
    actions: &[f32],
    adv: &[f32],
    ent_coef: f32,
) -> (f64, f64) {
    let n = adv.len();
    let means = policy.net.forward(obs, n).to_vec();
    let mut d_mean = vec![0.0f32; n * ACT_DIM];
    let mut pg_loss = 0.0f64;
    for i in 0..n {
        let (m, a) = (&means[i * ACT_DIM..(i + 1) * ACT_DIM], &actions[i * ACT_DIM..(i + 1) * ACT_DIM]);
        pg_loss -= (log_prob(m, &policy.log_std, a) * adv[i]) as f64 / n as f64;
        let dm = &mut d_mean[i * ACT_DIM..(i + 1) * ACT_DIM];
        log_prob_grad(m, &policy.log_std, a, -adv[i] / n as f32, dm, &mut policy.log_std_grad);
    }
    for g in &mut policy.log_std_grad {
        *g -= ent_coef;
    }
    policy.net.backward_params(&d_mean);
    (pg_loss, pg_loss - (ent_coef * entropy(&policy.log_std)) as f64)
}
