//! PPO with GAE (Schulman et al. 2017), read top to bottom: config and presets, the agent,
//! `train` (collect a rollout → GAE → clipped-surrogate epochs → metrics).
//!
//! `paper` is the study's code (seed notes §4): 128-128 tanh actor and critic with PyTorch's
//! default init and heads scaled by 0.1, log-std −1, separate Adam optimisers (4e-4 actor,
//! 8e-4 critic), L2 1e-3 on the critic, actor gradient norm clipped to 40, whole episodes until
//! ≥ 2048 steps, 10 epochs of minibatch 64, clip 0.2, observation normalisation clipped to ±5,
//! batch-wide advantage standardisation, no entropy bonus. Unlike the study, a time-limit
//! truncation bootstraps from V(s_T) (`bootstrap_truncation`).
//!
//! `tuned` starts from what is known to work for this env (CleanRL / RL Zoo): 16 envs,
//! observation and reward normalisation, λ 0.95, clip 0.18, lr 3e-4 annealed to 0, orthogonal
//! init, per-minibatch advantage normalisation, gradient norm 0.5. Four changes from those
//! settings make it solve (`docs/LEARNING.md`, *Solving*): γ 0.99 instead of 0.999, a tanh on the
//! mean (bounded actions, so the torque cost has a gradient), log-std starting at −1 instead
//! of 0, and 128-128 tanh networks instead of 64-64.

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
use crate::nn::math::{exp, uniform01};
use crate::nn::{Adam, GaussianPolicy, Init, Mlp};

/// The numeric knobs and their ranges (checked by `validate`, shown by the page).
pub const KNOBS: &[Knob] = &[
    Knob::real("gamma", 0.0, 1.0, false, true, "discount γ"),
    Knob::real("lambda", 0.0, 1.0, true, true, "GAE λ: how far advantages look ahead (0: one-step TD, 1: Monte Carlo)"),
    Knob::real("actor_lr", 0.0, 1.0, false, true, "actor (policy) learning rate"),
    Knob::real("critic_lr", 0.0, 1.0, false, true, "critic (value) learning rate"),
    Knob::real("clip", 0.0, 1.0, false, false, "surrogate clip ε"),
    Knob::real("ent_coef", 0.0, 1.0, true, true, "entropy bonus coefficient"),
    Knob::real("critic_l2", 0.0, 1.0, true, true, "L2 penalty on the critic's parameters"),
    Knob::real("max_grad_norm", 0.0, 1e6, false, true, "actor gradient-norm clip"),
    Knob::real("critic_max_grad_norm", 0.0, 1e6, false, true, "critic gradient-norm clip (none: no clip)").optional(),
    Knob::real("obs_clip", 0.0, 1e6, false, true, "observation clip after normalisation"),
    Knob::real("init_log_std", -5.0, 2.0, true, true, "initial log-std of the policy"),
    Knob::int("num_envs", 1.0, 64.0, "environments stepped in lock-step"),
    Knob::int("rollout_steps", 1.0, 100_000.0, "steps per env per rollout (whole episodes: the minimum total)"),
    Knob::int("epochs", 1.0, 100.0, "passes over each rollout"),
    Knob::int("minibatch_size", 1.0, 100_000.0, "minibatch size"),
    Knob::int("total_steps", 1.0, 1e12, "planned run length in env steps (for learning-rate annealing)"),
];

/// Every knob of PPO, with its valid range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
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
    /// Passes over each rollout, 1 to 100.
    pub epochs: usize,
    /// Minibatch size, 1 to 100,000.
    pub minibatch_size: usize,
    /// Surrogate clip ε, in (0, 1).
    pub clip: f32,
    /// Entropy bonus coefficient, ≥ 0.
    pub ent_coef: f32,
    /// L2 penalty coefficient on all critic parameters (the study's `l2_reg`), ≥ 0.
    pub critic_l2: f32,
    /// Actor gradient-norm clip, > 0.
    pub max_grad_norm: f32,
    /// Critic gradient-norm clip, > 0; `None` (the study) does not clip.
    pub critic_max_grad_norm: Option<f32>,
    /// Standardise advantages per minibatch (CleanRL) instead of once per batch (the study).
    pub norm_adv_per_minibatch: bool,
    /// Normalise observations by running statistics, clipped to ±`obs_clip`.
    pub normalize_obs: bool,
    /// Observation clip, > 0.
    pub obs_clip: f32,
    /// Scale rewards by the running std of the discounted return, clipped to ±10.
    pub normalize_reward: bool,
    /// A time-limit truncation bootstraps from V(s_T) (false: treated as a fall, the study's way).
    pub bootstrap_truncation: bool,
    /// Initial log-std of the Gaussian policy, in [−5, 2].
    pub init_log_std: f32,
    /// tanh on the actor's mean (the study's A2C does this; its PPO does not).
    pub tanh_mean: bool,
    pub actor: NetConfig,
    pub critic: NetConfig,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self::tuned()
    }
}

impl PpoConfig {
    /// The study's settings (seed notes §4), with truncation bootstrapped.
    pub fn paper() -> Self {
        let net = NetConfig {
            hidden: vec![128, 128],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::TorchDefault,
            head_gain: 0.1,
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
            epochs: 10,
            minibatch_size: 64,
            clip: 0.2,
            ent_coef: 0.0,
            critic_l2: 1e-3,
            max_grad_norm: 40.0,
            critic_max_grad_norm: None,
            norm_adv_per_minibatch: false,
            normalize_obs: true,
            obs_clip: 5.0,
            normalize_reward: false,
            bootstrap_truncation: true,
            init_log_std: -1.0,
            tanh_mean: false,
            actor: net.clone(),
            critic: net,
        }
    }

    /// Our preset for learning to walk (see the module docs).
    pub fn tuned() -> Self {
        let net = |head_gain| NetConfig {
            hidden: vec![128, 128],
            activation: Activation::Tanh,
            norm: Norm::None,
            init: Init::Orthogonal,
            head_gain,
        };
        Self {
            gamma: 0.99,
            lambda: 0.95,
            actor_lr: 3e-4,
            critic_lr: 3e-4,
            anneal_lr: true,
            total_steps: 5_000_000,
            num_envs: 16,
            rollout_steps: 256,
            whole_episodes: false,
            epochs: 10,
            minibatch_size: 256,
            clip: 0.18,
            ent_coef: 0.0,
            critic_l2: 0.0,
            max_grad_norm: 0.5,
            critic_max_grad_norm: Some(0.5),
            norm_adv_per_minibatch: true,
            normalize_obs: true,
            obs_clip: 10.0,
            normalize_reward: true,
            bootstrap_truncation: true,
            init_log_std: -1.0,
            tanh_mean: true,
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

/// A PPO run in progress: networks, optimisers, environments and the rollout being collected.
pub struct Ppo {
    pub config: PpoConfig,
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

impl Ppo {
    pub fn new(config: PpoConfig, env: &EnvConfig, seed: u64) -> Result<Self, String> {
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
    pub fn set_config(&mut self, config: PpoConfig) -> Result<(), String> {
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
            // V(s_t) is filled in for the whole rollout at once by `update` (see there).
            self.buffer.push(
                obs_e,
                &action,
                logp,
                reward,
                f32::NAN,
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

    /// GAE, then `epochs` passes of clipped-surrogate minibatch updates; returns the metrics.
    fn update(&mut self) -> IterationMetrics {
        let update_start = (self.clock)();
        let cfg = self.config.clone();
        let n = self.buffer.len();
        // --- values, bootstrap value and GAE ---
        // The critic does not change while a rollout is collected, and the matrix kernel gives
        // each row the same bits whatever the batch, so one batched pass over the rollout
        // equals a pass per step, at a fraction of the cost.
        self.buffer.values = self.critic.infer(&self.buffer.obs, n);
        let last_values = self.critic.infer(&self.obs, cfg.num_envs);
        let (mut adv, returns) =
            compute_gae(&self.buffer, &last_values, cfg.gamma, cfg.lambda, cfg.bootstrap_truncation);
        if !cfg.norm_adv_per_minibatch {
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

        // --- optimise ---
        let mb = cfg.minibatch_size.min(n);
        let mut order: Vec<usize> = (0..n).collect();
        let (mut pg_sum, mut v_sum, mut kl_sum, mut clip_sum, mut batches) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize);
        let (mut obs_mb, mut act_mb) = (Vec::new(), Vec::new());
        for _ in 0..cfg.epochs {
            shuffle(&mut order, &mut self.rng);
            for chunk in order.chunks(mb) {
                obs_mb.clear();
                act_mb.clear();
                for &i in chunk {
                    obs_mb.extend_from_slice(&self.buffer.obs[i * OBS_DIM..(i + 1) * OBS_DIM]);
                    act_mb.extend_from_slice(&self.buffer.actions[i * ACT_DIM..(i + 1) * ACT_DIM]);
                }
                let mut adv_mb: Vec<f32> = chunk.iter().map(|&i| adv[i]).collect();
                if cfg.norm_adv_per_minibatch {
                    standardize(&mut adv_mb);
                }

                // Critic: mean (V − R)² + l2 · Σθ².
                self.critic.zero_grad();
                let r_mb: Vec<f32> = chunk.iter().map(|&i| returns[i]).collect();
                v_sum += value_loss(&mut self.critic, &obs_mb, &r_mb, cfg.critic_l2);
                if let Some(max) = cfg.critic_max_grad_norm {
                    clip_grad_norm(&mut [&mut self.critic.grads], max);
                }
                self.critic_opt.step(&mut self.critic.params, &self.critic.grads);

                // Actor: the clipped surrogate.
                self.actor.zero_grad();
                let old: Vec<f32> = chunk.iter().map(|&i| self.buffer.log_probs[i]).collect();
                let stats = surrogate_loss(&mut self.actor, &obs_mb, &act_mb, &old, &adv_mb, cfg.clip, cfg.ent_coef);
                pg_sum += stats.policy_loss;
                kl_sum += stats.approx_kl;
                clip_sum += stats.clipfrac;
                clip_grad_norm(&mut [&mut self.actor.net.grads, &mut self.actor.log_std_grad], cfg.max_grad_norm);
                self.actor_opt.step(&mut self.actor.net.params, &self.actor.net.grads);
                self.log_std_opt.step(&mut self.actor.log_std, &self.actor.log_std_grad);
                batches += 1;
            }
        }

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
            policy_loss: Some(pg_sum / batches as f64),
            value_loss: Some(v_sum / batches as f64),
            entropy: Some(entropy(&self.actor.log_std) as f64),
            approx_kl: Some(kl_sum / batches as f64),
            clipfrac: Some(clip_sum / batches as f64),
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

fn observe(norm: &mut ObsNormalizer, enabled: bool, raw: &[f32], out: &mut [f32]) {
    if enabled {
        norm.observe(raw, out);
    } else {
        out.copy_from_slice(raw);
    }
}

/// Fisher–Yates with the run's generator.
pub(crate) fn shuffle(v: &mut [usize], rng: &mut Rng) {
    for i in (1..v.len()).rev() {
        let j = (uniform01(rng) * (i + 1) as f64) as usize;
        v.swap(i, j.min(i));
    }
}
