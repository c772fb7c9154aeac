//! The actor-critic core that A2C and PPO share, read top to bottom: the agent (networks,
//! optimisers, normalisers, the env pool, the rollout buffer, the run clock) and the training
//! loop — collect a rollout, then hand it to the algorithm's `update` (`a2c.rs`, `ppo.rs`),
//! which calls back into the core for GAE, learning-rate annealing, one gradient step of either
//! network (`nets.rs`) and the metrics. The configs' shared part is `shared_config.rs`.

pub use super::core_state::CoreState;
use super::envs::EnvPool;
use super::lens::GaeBatch;
use super::metrics::{episode_stats, Clock, EpisodeRecord, IterationMetrics, RunClock, TrainReport};
use super::nets::Networks;
use super::normalizer::{ObsNormalizer, RewardScaler};
use super::policy::{first_nonfinite, Policy};
use super::rollout::{compute_gae, explained_variance, RolloutBuffer};
pub(crate) use super::shared_config::config;
pub use super::shared_config::{Settings, SharedSettings, KNOBS};
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::episodes::{hips_at_limit, knees_at_limit, over_speed_reward};
use crate::env::{Action, EnvConfig};
use crate::nn::gaussian::{entropy, log_prob};
use crate::nn::Adam;
use crate::random::Rng;

/// An algorithm on the core: its config (declared by `config!`, which gives it
/// [`SharedSettings`]), and the update it makes of a collected rollout.
pub trait ActorCriticConfig: SharedSettings + Clone {
    /// Learns from the rollout in `core.buffer` (through the core's `advantages` and
    /// `anneal_learning_rates`, and `core.nets`' `critic_step` and `actor_step`) and returns
    /// the iteration's metrics (from `core.finish_iteration`).
    fn update(&self, core: &mut ActorCritic) -> IterationMetrics;
}

/// A run of A2C or PPO: the algorithm's config and the shared core.
pub struct Learner<C> {
    pub config: C,
    core: ActorCritic,
}

impl<C: ActorCriticConfig> Learner<C> {
    pub fn new(config: C, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        config.validate()?;
        Ok(Self { core: ActorCritic::new(config.settings(), env, seed)?, config })
    }

    /// Gives the run a wall clock (seconds) for `sps`, `wall_time` and the timings.
    pub fn set_clock(&mut self, clock: Clock) {
        self.core.clock.set(clock, self.core.pool.global_step);
    }

    pub fn global_step(&self) -> u64 {
        self.core.pool.global_step
    }

    pub fn env_pool(&mut self) -> &mut EnvPool {
        &mut self.core.pool
    }

    pub fn iteration(&self) -> u64 {
        self.core.iteration
    }

    /// The learning rates, λ and γ can change mid-run; the weights are kept. Validated as a
    /// whole, so a bad value changes nothing.
    pub fn set_config(&mut self, config: C) -> Result<(), String> {
        config.validate()?;
        self.core.set_settings(config.settings())?;
        self.config = config;
        Ok(())
    }

    /// Why the run stopped, if it diverged.
    pub fn diverged(&self) -> Option<&str> {
        self.core.diverged.as_deref()
    }

    /// Keeps (or stops keeping) what GAE reads of each rollout, for [`Learner::gae_batch`].
    pub fn keep_gae_batch(&mut self, on: bool) {
        self.core.keep_batch = on;
        if !on {
            self.core.kept_batch = None;
        }
    }

    /// What GAE read of the last rollout learned from, if kept.
    pub fn gae_batch(&self) -> Option<&GaeBatch> {
        self.core.kept_batch.as_ref()
    }

    /// The run's whole state, between any two env steps.
    pub fn state(&self) -> CoreState {
        self.core.state()
    }

    /// The run of `config` on `env` as `state` left it: training goes on as if never stopped.
    /// Refused if the state does not fit the config (network shapes, env count) or its env
    /// pool does not replay (`EnvPool::restore`).
    pub fn restore(config: C, env: &EnvConfig, state: &CoreState) -> Result<Self, String> {
        let mut learner = Self::new(config, env, state.pool.run_seed)?;
        learner.core.set_state(env, state)?;
        Ok(learner)
    }

    /// The deterministic (mean-action) policy, for evaluation, the viewer and policy files.
    pub fn policy(&self) -> Policy {
        let core = &self.core;
        Policy::Gaussian {
            obs_norm: core.settings.normalize_obs.then(|| core.obs_norm.clone()),
            actor: core.nets.actor.net.clone(),
            log_std: core.nets.actor.log_std.clone(),
        }
    }

    /// Trains for (at least) `env_steps` more env steps, and stops early once `iterations`
    /// iterations have been completed.
    pub fn train_until(&mut self, env_steps: u64, iterations: u64) -> Result<TrainReport, String> {
        let (config, core) = (&self.config, &mut self.core);
        let mut report = TrainReport::default();
        let start = core.pool.global_step;
        let target = start + env_steps;
        if let Some(why) = &core.diverged {
            return Err(why.clone());
        }
        while core.pool.global_step < target && core.iteration < iterations {
            // --- collect rollout ---
            core.collect_step()?;
            if core.rollout_full() {
                let metrics = config.update(core);
                // --- stop on divergence ---: nothing non-finite is plotted or trained on.
                if let Some(what) = core.nonfinite(&metrics) {
                    let why = format!("diverged at iteration {}: {what} is not finite", metrics.iteration);
                    core.diverged = Some(why.clone());
                    return Err(why);
                }
                report.episodes.append(&mut core.pending);
                report.iterations.push(metrics);
            }
        }
        report.env_steps = core.pool.global_step - start;
        Ok(report)
    }
}

/// What an algorithm's update measured, for the iteration's metrics.
pub struct Losses {
    pub policy_loss: f64,
    pub value_loss: f64,
    pub approx_kl: Option<f64>,
    pub clipfrac: Option<f64>,
}

/// Networks, optimisers, environments and the rollout being collected.
pub struct ActorCritic {
    pub settings: Settings,
    pub nets: Networks,
    pub obs_norm: ObsNormalizer,
    pub reward_scaler: RewardScaler,
    pub pool: EnvPool,
    /// The current (normalised) observation of every env, `num_envs × OBS_DIM`.
    pub obs: Vec<f32>,
    pub buffer: RolloutBuffer,
    /// Episodes that ended in the rollout being collected.
    pub pending: Vec<EpisodeRecord>,
    /// Exploration noise and minibatch order.
    pub rng: Rng,
    pub iteration: u64,
    pub clock: RunClock,
    /// Why the run stopped, if it diverged (then it trains no more).
    pub diverged: Option<String>,
    /// Whether to keep what GAE read of each rollout (for the page's λ lens), and the last kept.
    /// A view only: neither changes training, and neither is in a checkpoint.
    pub keep_batch: bool,
    pub kept_batch: Option<GaeBatch>,
}

impl ActorCritic {
    pub fn new(settings: Settings, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        let s = &settings;
        let mut init_rng = Rng::new(seed ^ 0x5eed_0001);
        let actor = s.actor.build_policy(OBS_DIM, ACT_DIM, s.tanh_mean, s.init_log_std, &mut init_rng)?;
        let critic = s.critic.build(OBS_DIM, 1, false, &mut init_rng)?;
        let pool = EnvPool::new(env, s.num_envs, seed)?;
        let mut obs_norm = ObsNormalizer::new(OBS_DIM, s.obs_clip);
        obs_norm.frozen = !s.normalize_obs;
        let mut core = Self {
            nets: Networks {
                actor_opt: Adam::new(actor.net.params.len(), s.actor_lr),
                log_std_opt: Adam::new(ACT_DIM, s.actor_lr),
                critic_opt: Adam::new(critic.params.len(), s.critic_lr),
                actor,
                critic,
                nonfinite: None,
            },
            reward_scaler: RewardScaler::new(s.num_envs, s.gamma as f64, 10.0),
            buffer: RolloutBuffer::new(s.num_envs, OBS_DIM, ACT_DIM),
            obs: vec![0.0; s.num_envs * OBS_DIM],
            obs_norm,
            pool,
            pending: Vec::new(),
            rng: Rng::new(seed ^ 0x5eed_0002),
            iteration: 0,
            clock: RunClock::default(),
            diverged: None,
            keep_batch: false,
            kept_batch: None,
            settings,
        };
        for e in 0..core.settings.num_envs {
            let raw = *core.pool.obs(e);
            core.observe(e, &raw);
        }
        Ok(core)
    }

    pub(super) fn set_settings(&mut self, settings: Settings) -> Result<(), String> {
        let (a, b) = (&settings, &self.settings);
        let same_shape = a.actor == b.actor
            && a.critic == b.critic
            && a.num_envs == b.num_envs
            && a.whole_episodes == b.whole_episodes
            && a.tanh_mean == b.tanh_mean;
        if !same_shape {
            return Err(
                "networks, num_envs, whole_episodes and tanh_mean are fixed for a run: restart to change them".into()
            );
        }
        self.obs_norm.frozen = !settings.normalize_obs;
        self.obs_norm.clip = settings.obs_clip;
        self.reward_scaler.gamma = settings.gamma as f64;
        self.settings = settings;
        Ok(())
    }

    /// The first quantity of the last update that is not finite: a loss or gradient as the
    /// networks saw it, the iteration's losses, or a parameter after the update.
    fn nonfinite(&self, m: &IterationMetrics) -> Option<&'static str> {
        let finite = |xs: &[f32]| xs.iter().all(|x| x.is_finite());
        let nets = &self.nets;
        nets.nonfinite
            .or_else(|| m.policy_loss.is_some_and(|l| !l.is_finite()).then_some("the policy loss"))
            .or_else(|| m.value_loss.is_some_and(|l| !l.is_finite()).then_some("the value loss"))
            .or_else(|| (!finite(&nets.actor.net.params)).then_some("an actor parameter"))
            .or_else(|| (!finite(&nets.actor.log_std)).then_some("the policy's log-std"))
            .or_else(|| {
                nets.actor.log_std.iter().any(|l| !l.exp().is_finite()).then_some("the policy's standard deviation")
            })
            .or_else(|| (!finite(&nets.critic.params)).then_some("a critic parameter"))
    }

    /// Normalises env `e`'s raw observation into `obs` (updating the statistics).
    fn observe(&mut self, e: usize, raw: &[f32]) {
        let out = &mut self.obs[e * OBS_DIM..(e + 1) * OBS_DIM];
        if self.settings.normalize_obs {
            self.obs_norm.observe(raw, out);
        } else {
            out.copy_from_slice(raw);
        }
        // The learner's observation only: the normaliser's statistics above are the clean
        // observation's, and a policy file's evaluations see no noise.
        if let Some(sd) = self.settings.obs_noise.filter(|&sd| sd > 0.0) {
            for x in out.iter_mut() {
                *x += sd * self.rng.normal() as f32;
            }
        }
    }

    /// Whether the rollout is complete: `rollout_steps` per env, or with `whole_episodes` at
    /// least `rollout_steps` steps ending at an episode's end.
    fn rollout_full(&self) -> bool {
        let (s, b) = (&self.settings, &self.buffer);
        if s.whole_episodes {
            let episode_ended = b.terminated.last() == Some(&true) || b.truncated.last() == Some(&true);
            b.len() >= s.rollout_steps && episode_ended
        } else {
            b.len() >= s.rollout_steps * s.num_envs
        }
    }

    /// Steps every env once with actions sampled from the policy.
    fn collect_step(&mut self) -> Result<(), String> {
        let n = self.settings.num_envs;
        let t0 = self.clock.now();
        let means = self.nets.actor.net.forward_eval(&self.obs, n).to_vec();
        let mut actions = vec![0.0f32; n * ACT_DIM];
        for e in 0..n {
            let (m, a) = (&means[e * ACT_DIM..(e + 1) * ACT_DIM], &mut actions[e * ACT_DIM..(e + 1) * ACT_DIM]);
            self.nets.actor.sample(m, &mut self.rng, a);
        }
        // Refuse before stepping anything, so a diverged policy leaves every env consistent.
        if let Some(a) = first_nonfinite(&actions) {
            let why = format!(
                "diverged at iteration {}: an action is not finite ({a}) at env step {}; lower the learning rate or restart",
                self.iteration, self.pool.global_step
            );
            self.diverged = Some(why.clone());
            return Err(why);
        }
        let t1 = self.clock.now();
        self.clock.timings.policy += t1 - t0;
        let actions: Vec<Action> = actions.chunks_exact(ACT_DIM).map(|a| a.try_into().expect("ACT_DIM")).collect();
        // The envs' physics side by side over the threads; what follows goes in env order.
        let steps = self.pool.step_all(&actions, self.iteration)?;
        for (e, (s, action)) in steps.into_iter().zip(actions).enumerate() {
            let logp = log_prob(&means[e * ACT_DIM..(e + 1) * ACT_DIM], &self.nets.actor.log_std, &action);
            let ended = s.step.terminated || s.step.truncated;
            let mut learnt = s.step.reward;
            if let Some(c) = self.settings.hip_limit_penalty {
                learnt -= c as f64 * hips_at_limit(&s.step.obs) as f64;
            }
            if let Some(c) = self.settings.knee_limit_penalty {
                learnt -= c as f64 * knees_at_limit(&s.step.obs) as f64;
            }
            if let Some(cap) = self.settings.speed_cap {
                learnt -= over_speed_reward(&s.step.obs, cap);
            }
            let reward =
                if self.settings.normalize_reward { self.reward_scaler.scale(e, learnt, ended) } else { learnt as f32 };
            let truncated = s.step.truncated && !s.step.terminated;
            let truncation_value = if truncated {
                let mut last = [0.0f32; OBS_DIM];
                if self.settings.normalize_obs {
                    self.obs_norm.normalize(&s.step.obs, &mut last);
                } else {
                    last.copy_from_slice(&s.step.obs);
                }
                self.nets.critic.infer(&last, 1)[0]
            } else {
                0.0
            };
            let obs_e = &self.obs[e * OBS_DIM..(e + 1) * OBS_DIM];
            // V(s_t) is filled in for the whole rollout at once by `advantages` (see there).
            self.buffer.push(obs_e, &action, logp, reward, f32::NAN, s.step.terminated, truncated, truncation_value);
            self.observe(e, &s.next_obs);
            if let Some(rec) = s.finished {
                self.pending.push(rec);
            }
        }
        self.clock.timings.env += self.clock.now() - t1;
        Ok(())
    }

    /// --- bootstrap value and GAE ---: the rollout's values V(s_t), the bootstrap values of
    /// the envs' current observations, and GAE's advantages and value targets.
    pub fn advantages(&mut self) -> (Vec<f32>, Vec<f32>) {
        let s = &self.settings;
        // The critic does not change while a rollout is collected, and the matrix kernel gives
        // each row the same bits whatever the batch, so one batched pass over the rollout
        // equals a pass per step, at a fraction of the cost.
        self.buffer.values = self.nets.critic.infer(&self.buffer.obs, self.buffer.len());
        let last_values = self.nets.critic.infer(&self.obs, s.num_envs);
        if self.keep_batch {
            let (g, l, b, it) = (s.gamma, s.lambda, s.bootstrap_truncation, self.iteration);
            self.kept_batch = Some(GaeBatch::of_rollout(&self.buffer, &last_values, g, l, b, it));
        }
        compute_gae(&self.buffer, &last_values, s.gamma, s.lambda, s.bootstrap_truncation)
    }

    /// Sets every optimiser's learning rate for this iteration: the configured one, annealed
    /// linearly to 0 over `total_steps` if `anneal_lr`.
    pub fn anneal_learning_rates(&mut self) {
        let s = &self.settings;
        let frac =
            if s.anneal_lr { (1.0 - self.pool.global_step as f64 / s.total_steps as f64).max(0.0) as f32 } else { 1.0 };
        self.nets.actor_opt.lr = s.actor_lr * frac;
        self.nets.log_std_opt.lr = s.actor_lr * frac;
        self.nets.critic_opt.lr = s.critic_lr * frac;
    }

    /// --- record metrics ---: the iteration's metrics (its update began at `started`), and
    /// the buffer cleared for the next rollout.
    pub fn finish_iteration(&mut self, started: f64, losses: Losses, returns: &[f32]) -> IterationMetrics {
        let now = self.clock.now();
        self.clock.timings.update += now - started;
        let (ret_mean, ret_max, len_mean) = episode_stats(&self.pending);
        let mut metrics = IterationMetrics {
            iteration: self.iteration,
            global_step: self.pool.global_step,
            episodes: self.pending.len() as u32,
            episodic_return_mean: ret_mean,
            episodic_return_max: ret_max,
            episodic_length_mean: len_mean,
            policy_loss: Some(losses.policy_loss),
            value_loss: Some(losses.value_loss),
            entropy: Some(entropy(&self.nets.actor.log_std) as f64),
            approx_kl: losses.approx_kl,
            clipfrac: losses.clipfrac,
            explained_variance: Some(explained_variance(&self.buffer.values, returns)).filter(|v| v.is_finite()),
            learning_rate: self.nets.actor_opt.lr as f64,
            ..IterationMetrics::default()
        };
        self.clock.end_iteration(now, self.pool.global_step, &mut metrics);
        self.buffer.clear();
        self.iteration += 1;
        metrics
    }
}
