//! A2C with GAE (Mnih et al. 2016, advantages by Schulman et al. 2016), read top to bottom:
//! config and presets, the agent, `train` (collect a rollout → GAE → one critic step and one
//! actor step on the whole batch → metrics).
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
//! RMSprop; there is no gSDE).

use serde::{Deserialize, Serialize};

use super::envs::EnvPool;
use super::metrics::{episode_stats, no_clock, Clock, EpisodeRecord, IterationMetrics, Timings, TrainReport};
use super::nets::{value_loss, Activation, NetConfig, Norm};
use super::normalizer::{ObsNormalizer, RewardScaler};
use super::rollout::{compute_gae, explained_variance, standardize, RolloutBuffer};
use super::{check_finite_actions, check_knobs, Knob, Policy};
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::{Action, EnvConfig, Rng};
use crate::nn::adam::clip_grad_norm;
use crate::nn::gaussian::{entropy, log_prob, log_prob_grad};
use crate::nn::{Adam, GaussianPolicy, Init, Mlp};

/// The numeric knobs and their ranges (checked by `validate`, shown by the page).
pub const KNOBS: &[Knob] = &[
    Knob::real("gamma", 0.0, 1.0, false, true, "discount γ"),
    Knob::real("lambda", 0.0, 1.0, true, true, "GAE λ: how far advantages look ahead (0: one-step TD, 1: Monte Carlo)"),
    Knob::real("actor_lr", 0.0, 1.0, false, true, "actor (policy) learning rate"),
    Knob::real("critic_lr", 0.0, 1.0, false, true, "critic (value) learning rate"),
    Knob::real("ent_coef", 0.0, 1.0, true, true, "entropy bonus coefficient"),
    Knob::real("critic_l2", 0.0, 1.0, true, true, "L2 penalty on the critic's parameters"),
    Knob::real("max_grad_norm", 0.0, 1e6, false, true, "actor gradient-norm clip"),
    Knob::real("critic_max_grad_norm", 0.0, 1e6, false, true, "critic gradient-norm clip (none: no clip)").optional(),
    Knob::real("obs_clip", 0.0, 1e6, false, true, "observation clip after normalisation"),
    Knob::real("init_log_std", -5.0, 2.0, true, true, "initial log-std of the policy"),
    Knob::int("num_envs", 1.0, 64.0, "environments stepped in lock-step"),
    Knob::int("rollout_steps", 1.0, 100_000.0, "steps per env per rollout (whole episodes: the minimum total)"),
    Knob::int("total_steps", 1.0, 1e12, "planned run length in env steps (for learning-rate annealing)"),
];

/// Every knob of A2C, with its valid range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct A2cConfig {
    /// Discount γ, in (0, 1].
    pub gamma: f32,
    /// GAE λ, in [0, 1].
    pub lambda: f32,
    /// Actor learning rate, in (0, 1].
    pub actor_lr: f32,
    /// Critic learning rate, in (0, 1].
    pub critic_lr: f32,
    /// Anneal both learning rates linearly to 0 over `total_steps`.
    pub anneal_lr: bool,
    /// The run's planned length in env steps (for annealing), ≥ 1.
    pub total_steps: u64,
    /// Environments stepped in lock-step, 1 to 64.
    pub num_envs: usize,
    /// Steps per env per rollout (1 to 100,000); with `whole_episodes`, the minimum total.
    pub rollout_steps: usize,
    /// Collect whole episodes until at least `rollout_steps` steps (the study's way; one env).
    pub whole_episodes: bool,
    /// Entropy bonus coefficient, ≥ 0.
    pub ent_coef: f32,
    /// L2 penalty coefficient on all critic parameters (the study's `l2_reg`), ≥ 0.
    pub critic_l2: f32,
    /// Actor gradient-norm clip, > 0.
    pub max_grad_norm: f32,
    /// Critic gradient-norm clip, > 0; `None` (the study) does not clip.
    pub critic_max_grad_norm: Option<f32>,
    /// Normalise observations by running statistics, clipped to ±`obs_clip`.
    pub normalize_obs: bool,
    /// Observation clip, > 0.
    pub obs_clip: f32,
    /// Scale rewards by the running std of the discounted return, clipped to ±10.
    pub normalize_reward: bool,
    /// A time-limit truncation bootstraps from V(s_T) (false: treated as a fall, the study's way).
    pub bootstrap_truncation: bool,
    /// Standardise advantages over the batch (the study does; RL Zoo's A2C does not).
    pub normalize_advantage: bool,
    /// Initial log-std of the Gaussian policy, in [−5, 2].
    pub init_log_std: f32,
    /// tanh on the actor's mean (the study's A2C does this; its PPO does not).
    pub tanh_mean: bool,
    pub actor: NetConfig,
    pub critic: NetConfig,
}

impl Default for A2cConfig {
    fn default() -> Self {
        Self::tuned()
    }
}

impl A2cConfig {
    /// The study's settings (seed notes §3), with truncation bootstrapped.
    pub fn paper() -> Self {
        let net = NetConfig {
            hidden: vec![200, 128],
            activation: Activation::Relu,
            norm: Norm::Affine,
            init: Init::Normal,
            head_gain: 1.0,
        };
        Self {
            gamma: 0.99,
            lambda: 0.99,
            actor_lr: 4e-4,
            critic_lr: 8e-4,
            anneal_lr: false,
            total_steps: 3_000_000,
            num_envs: 1,
            rollout_steps: 2048,
            whole_episodes: true,
            ent_coef: 0.0,
            critic_l2: 1e-3,
            max_grad_norm: 40.0,
            critic_max_grad_norm: None,
            normalize_obs: true,
            obs_clip: 5.0,
            normalize_reward: false,
            bootstrap_truncation: true,
            normalize_advantage: true,
            init_log_std: -1.0,
            tanh_mean: true,
            actor: net.clone(),
            critic: net,
        }
    }

    /// Our preset for learning to walk (see the module docs).
    pub fn tuned() -> Self {
        let net = |head_gain| NetConfig {
            hidden: vec![64, 64],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::Orthogonal,
            head_gain,
        };
        Self {
            gamma: 0.99,
            lambda: 0.9,
            actor_lr: 7e-4,
            critic_lr: 7e-4,
            anneal_lr: true,
            total_steps: 5_000_000,
            num_envs: 16,
            rollout_steps: 8,
            whole_episodes: false,
            ent_coef: 0.0,
            critic_l2: 0.0,
            max_grad_norm: 0.5,
            critic_max_grad_norm: Some(0.5),
            normalize_obs: true,
            obs_clip: 10.0,
            normalize_reward: true,
            bootstrap_truncation: true,
            normalize_advantage: false,
            init_log_std: -1.0,
            tanh_mean: false,
            actor: net(0.01),
            critic: net(1.0),
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_knobs(KNOBS, self)?;
        if self.whole_episodes && self.num_envs != 1 {
            return Err("whole_episodes collects from one env: set num_envs to 1".into());
        }
        self.actor.validate("actor")?;
        self.critic.validate("critic")
    }
}

/// An A2C run in progress: networks, optimisers, environments and the rollout being collected.
pub struct A2c {
    pub config: A2cConfig,
    actor: GaussianPolicy,
    critic: Mlp,
    actor_opt: Adam,
    log_std_opt: Adam,
    critic_opt: Adam,
    obs_norm: ObsNormalizer,
    reward_scaler: RewardScaler,
    pool: EnvPool,
    /// The current (normalised) observation of every env, `num_envs × OBS_DIM`.
    obs: Vec<f32>,
    buffer: RolloutBuffer,
    /// Episodes that ended in the rollout being collected.
    pending: Vec<EpisodeRecord>,
    rng: Rng,
    iteration: u64,
    clock: Clock,
    started_at: f64,
    iteration_started: (f64, u64),
    /// Where this iteration's time went so far.
    timings: Timings,
}

impl A2c {
    pub fn new(config: A2cConfig, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        config.validate()?;
        let mut init_rng = Rng::new(seed ^ 0x5eed_0001);
        let actor =
            config.actor.build_policy(OBS_DIM, ACT_DIM, config.tanh_mean, config.init_log_std, &mut init_rng)?;
        let critic = config.critic.build(OBS_DIM, 1, false, &mut init_rng)?;
        let pool = EnvPool::new(env, config.num_envs, seed)?;
        let mut obs_norm = ObsNormalizer::new(OBS_DIM, config.obs_clip);
        obs_norm.frozen = !config.normalize_obs;
        let mut obs = vec![0.0; config.num_envs * OBS_DIM];
        for e in 0..config.num_envs {
            observe(&mut obs_norm, config.normalize_obs, pool.obs(e), &mut obs[e * OBS_DIM..(e + 1) * OBS_DIM]);
        }
        Ok(Self {
            actor_opt: Adam::new(actor.net.params.len(), config.actor_lr),
            log_std_opt: Adam::new(ACT_DIM, config.actor_lr),
            critic_opt: Adam::new(critic.params.len(), config.critic_lr),
            reward_scaler: RewardScaler::new(config.num_envs, config.gamma as f64, 10.0),
            buffer: RolloutBuffer::new(config.num_envs, OBS_DIM, ACT_DIM),
            actor,
            critic,
            obs_norm,
            pool,
            obs,
            pending: Vec::new(),
            rng: Rng::new(seed ^ 0x5eed_0002),
            iteration: 0,
            clock: no_clock(),
            started_at: 0.0,
            iteration_started: (0.0, 0),
            timings: Timings::default(),
            config,
        })
    }

    /// Gives the run a wall clock (seconds) for `sps` and `wall_time`.
    pub fn set_clock(&mut self, clock: Clock) {
        self.started_at = clock();
        self.iteration_started = (self.started_at, self.pool.global_step);
        self.clock = clock;
    }

    pub fn global_step(&self) -> u64 {
        self.pool.global_step
    }

    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// The learning rates, λ and γ can change mid-run; the weights are kept. Validated as a
    /// whole, so a bad value changes nothing.
    pub fn set_config(&mut self, config: A2cConfig) -> Result<(), String> {
        config.validate()?;
        let same_shape = config.actor == self.config.actor
            && config.critic == self.config.critic
            && config.num_envs == self.config.num_envs
            && config.whole_episodes == self.config.whole_episodes
            && config.tanh_mean == self.config.tanh_mean;
        if !same_shape {
            return Err(
                "networks, num_envs, whole_episodes and tanh_mean are fixed for a run: restart to change them".into()
            );
        }
        self.obs_norm.frozen = !config.normalize_obs;
        self.obs_norm.clip = config.obs_clip;
        self.reward_scaler.gamma = config.gamma as f64;
        self.config = config;
        Ok(())
    }

    /// The deterministic (mean-action) policy, for evaluation, the viewer and policy files.
    pub fn policy(&self) -> Policy {
        Policy::Gaussian {
            obs_norm: self.config.normalize_obs.then(|| self.obs_norm.clone()),
            actor: self.actor.net.clone(),
            log_std: self.actor.log_std.clone(),
        }
    }

    /// Trains for (at least) `env_steps` more env steps, a slice of the run.
    pub fn train(&mut self, env_steps: u64) -> Result<TrainReport, String> {
        self.train_until(env_steps, u64::MAX)
    }

    /// As `train`, but also stops once `iterations` iterations have been completed.
    pub fn train_until(&mut self, env_steps: u64, iterations: u64) -> Result<TrainReport, String> {
        let mut report = TrainReport::default();
        let start = self.pool.global_step;
        let target = start + env_steps;
        while self.pool.global_step < target && self.iteration < iterations {
            self.collect_step()?;
            let full = if self.config.whole_episodes {
                let episode_ended =
                    self.buffer.terminated.last() == Some(&true) || self.buffer.truncated.last() == Some(&true);
                self.buffer.len() >= self.config.rollout_steps && episode_ended
            } else {
                self.buffer.len() >= self.config.rollout_steps * self.config.num_envs
            };
            if full {
                let metrics = self.update();
                report.episodes.append(&mut self.pending);
                report.iterations.push(metrics);
            }
        }
        report.env_steps = self.pool.global_step - start;
        Ok(report)
    }

    /// Steps every env once with actions sampled from the policy.
    fn collect_step(&mut self) -> Result<(), String> {
        let n = self.config.num_envs;
        let t0 = (self.clock)();
        let means = self.actor.net.forward_eval(&self.obs, n).to_vec();
        let values = self.critic.forward_eval(&self.obs, n).to_vec();
        let mut actions = vec![0.0f32; n * ACT_DIM];
        for e in 0..n {
            let (m, a) = (&means[e * ACT_DIM..(e + 1) * ACT_DIM], &mut actions[e * ACT_DIM..(e + 1) * ACT_DIM]);
            self.actor.sample(m, &mut self.rng, a);
        }
        // Refuse before stepping anything, so a diverged policy leaves every env consistent.
        check_finite_actions(&actions, self.pool.global_step)?;
        let t1 = (self.clock)();
        self.timings.policy += t1 - t0;
        for e in 0..n {
            let action: Action = actions[e * ACT_DIM..(e + 1) * ACT_DIM].try_into().expect("ACT_DIM");
            let m = &means[e * ACT_DIM..(e + 1) * ACT_DIM];
            let logp = log_prob(m, &self.actor.log_std, &action);
            let s = self.pool.step(e, &action, self.iteration).map_err(|err| err.to_string())?;
            let ended = s.step.terminated || s.step.truncated;
            let reward = if self.config.normalize_reward {
                self.reward_scaler.scale(e, s.step.reward, ended)
            } else {
                s.step.reward as f32
            };
            let truncation_value = if s.step.truncated && !s.step.terminated {
                let mut last = [0.0f32; OBS_DIM];
                self.obs_norm_apply(&s.step.obs, &mut last);
                self.critic.infer(&last, 1)[0]
            } else {
                0.0
            };
            let obs_e = &self.obs[e * OBS_DIM..(e + 1) * OBS_DIM];
            self.buffer.push(
                obs_e,
                &action,
                logp,
                reward,
                values[e],
                s.step.terminated,
                s.step.truncated && !s.step.terminated,
                truncation_value,
            );
            let next = s.next_obs;
            let out = &mut self.obs[e * OBS_DIM..(e + 1) * OBS_DIM];
            observe(&mut self.obs_norm, self.config.normalize_obs, &next, out);
            if let Some(rec) = s.finished {
                self.pending.push(rec);
            }
        }
        self.timings.env += (self.clock)() - t1;
        Ok(())
    }

    fn obs_norm_apply(&self, raw: &[f32], out: &mut [f32]) {
        if self.config.normalize_obs {
            self.obs_norm.normalize(raw, out);
        } else {
            out.copy_from_slice(raw);
        }
    }

    /// GAE, then one critic step and one actor step on the whole batch; returns the metrics.
    fn update(&mut self) -> IterationMetrics {
        let update_start = (self.clock)();
        let cfg = self.config.clone();
        // --- bootstrap value and GAE ---
        let last_values = self.critic.infer(&self.obs, cfg.num_envs);
        let (mut adv, returns) =
            compute_gae(&self.buffer, &last_values, cfg.gamma, cfg.lambda, cfg.bootstrap_truncation);
        if cfg.normalize_advantage {
            standardize(&mut adv);
        }
        let frac = if cfg.anneal_lr {
            (1.0 - self.pool.global_step as f64 / cfg.total_steps as f64).max(0.0) as f32
        } else {
            1.0
        };
        self.actor_opt.lr = cfg.actor_lr * frac;
        self.log_std_opt.lr = cfg.actor_lr * frac;
        self.critic_opt.lr = cfg.critic_lr * frac;

        // --- critic: one step on mean (V − R)² + l2 · Σθ² ---
        self.critic.zero_grad();
        let v_loss = value_loss(&mut self.critic, &self.buffer.obs, &returns, cfg.critic_l2);
        if let Some(max) = cfg.critic_max_grad_norm {
            clip_grad_norm(&mut [&mut self.critic.grads], max);
        }
        self.critic_opt.step(&mut self.critic.params, &self.critic.grads);

        // --- actor: one step on −mean(log π(a|s) · A) − ent_coef · H ---
        self.actor.zero_grad();
        let (pg_loss, _) =
            policy_gradient_loss(&mut self.actor, &self.buffer.obs, &self.buffer.actions, &adv, cfg.ent_coef);
        clip_grad_norm(&mut [&mut self.actor.net.grads, &mut self.actor.log_std_grad], cfg.max_grad_norm);
        self.actor_opt.step(&mut self.actor.net.params, &self.actor.net.grads);
        self.log_std_opt.step(&mut self.actor.log_std, &self.actor.log_std_grad);

        // --- record metrics ---
        let now = (self.clock)();
        self.timings.update += now - update_start;
        let (t0, s0) = self.iteration_started;
        let steps = self.pool.global_step - s0;
        let (ret_mean, ret_max, len_mean) = episode_stats(&self.pending);
        let metrics = IterationMetrics {
            iteration: self.iteration,
            global_step: self.pool.global_step,
            episodes: self.pending.len() as u32,
            episodic_return_mean: ret_mean,
            episodic_return_max: ret_max,
            episodic_length_mean: len_mean,
            policy_loss: Some(pg_loss),
            value_loss: Some(v_loss),
            entropy: Some(entropy(&self.actor.log_std) as f64),
            approx_kl: None,
            clipfrac: None,
            explained_variance: Some(explained_variance(&self.buffer.values, &returns)).filter(|v| v.is_finite()),
            learning_rate: self.actor_opt.lr as f64,
            epsilon: None,
            states: None,
            sps: if now > t0 { steps as f64 / (now - t0) } else { 0.0 },
            wall_time: now - self.started_at,
            timings: std::mem::take(&mut self.timings),
        };
        self.iteration_started = (now, self.pool.global_step);
        self.buffer.clear();
        self.iteration += 1;
        metrics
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

fn observe(norm: &mut ObsNormalizer, enabled: bool, raw: &[f32], out: &mut [f32]) {
    if enabled {
        norm.observe(raw, out);
    } else {
        out.copy_from_slice(raw);
    }
}
