//! Tabular Q-learning on a discretised state (Watkins 1989), read top to bottom: config and
//! presets, the table, the agent, `train` (one ε-greedy step, one update, an iteration per
//! episode).
//!
//! `paper` is the study's code (seed notes §2): observation indices 0–13 (the lidar dropped),
//! 20 bins each over its bounds — (0, π) for every angle, which does not match the signed
//! values the env produces — 10 levels per joint (10⁴ joint actions, no zero level),
//! ε = 0.004 / episode, γ 0.99. Its bugs are fixed: the action is drawn once per step (the study
//! drew it twice, so exploring steps updated an action it never took), terminal states are not
//! bootstrapped (a time-limit truncation still is), and bin indices are clipped into range.
//!
//! `tuned` is ours: nine features with bounds that match the real observation ranges, 2–3 bins
//! each (8,748 states), three levels per joint (−1, 0, 1: 81 actions), ε decaying from 1 to
//! 0.05, α 0.1.
//!
//! The table (`q_table.rs`) is sparse: a state's row holds only the actions that were ever updated, sorted;
//! the rest are 0, exactly as in the study's dense zero-initialised rows. Greedy ties go to the
//! lowest action index (numpy's argmax), so the sparse table acts exactly as the dense one would.
//! Values are f32 (the study: float64; returns are O(100), so 7 digits are plenty).

use serde::{Deserialize, Serialize};

use super::envs::{EnvPool, PoolState};
use super::metrics::{Clock, IterationMetrics, RunClock, Timings, TrainReport};
use super::policy::Policy;
use super::policy_file::PolicyData;
pub use super::q_table::{Discretizer, QTable, QTableStats, TabularPolicy};
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::EnvConfig;
use crate::knobs::{check_knobs, Knob};
use crate::random::Rng;

/// A feature's knobs (its bounds are checked as a pair).
pub const FEATURE_KNOBS: &[Knob] = &[
    Knob::int("index", 0.0, (OBS_DIM - 1) as f64, "observation index"),
    Knob::int("bins", 1.0, 255.0, "bins over [low, high]"),
];

/// One observation feature and how it is binned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Feature {
    /// Observation index.
    pub index: usize,
    /// Values ≤ `low` fall in bin 0, values ≥ `high` in the last bin.
    pub low: f64,
    pub high: f64,
    pub bins: usize,
}

/// The exploration schedule (episodes count from 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Epsilon {
    /// ε = c / episode (the study: c = 0.004).
    Inverse { c: f64 },
    /// ε = max(end, start · decay^(episode − 1)).
    Exponential { start: f64, end: f64, decay: f64 },
}

/// The exploration schedules' knobs.
pub const INVERSE_EPSILON_KNOBS: &[Knob] = &[Knob::real("c", 0.0, 1.0, true, true, "ε = c / episode")];
pub const EXPONENTIAL_EPSILON_KNOBS: &[Knob] = &[
    Knob::real("start", 0.0, 1.0, true, true, "ε of the first episode"),
    Knob::real("end", 0.0, 1.0, true, true, "the floor ε decays to"),
    Knob::real("decay", 0.0, 1.0, false, true, "ε's factor per episode"),
];

/// The numeric knobs and their ranges (checked by `validate`, shown by the page).
pub const KNOBS: &[Knob] = &[
    Knob::real("alpha", 0.0, 1.0, false, true, "learning rate α (the study labels it λ in its plots)").raise(
        "each update moves Q(s, a) further towards its new target: faster, noisier learning that forgets sooner",
    ),
    Knob::real("gamma", 0.0, 1.0, false, true, "discount γ").raise(crate::algo::shared_config::GAMMA_RAISE),
    Knob::int("levels", 2.0, 16.0, "action levels per joint"),
];

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QLearningConfig {
    /// Learning rate α (the study calls it λ in its plots).
    pub alpha: f64,
    /// Discount γ.
    pub gamma: f64,
    /// The discretised state: 1 to 16 features whose bin counts multiply to at most 2¹²⁸.
    pub features: Vec<Feature>,
    /// Action levels per joint (level k of L is −1 + 2k/(L − 1)).
    pub levels: usize,
    pub epsilon: Epsilon,
}

impl Default for QLearningConfig {
    fn default() -> Self {
        Self::tuned()
    }
}

/// The study's bounds per observation index 0–13.
const PAPER_BOUNDS: [(f64, f64); 14] = [
    (0.0, std::f64::consts::PI),
    (-2.0, 2.0),
    (-1.0, 1.0),
    (-1.0, 1.0),
    (0.0, std::f64::consts::PI),
    (-2.0, 2.0),
    (0.0, std::f64::consts::PI),
    (-2.0, 2.0),
    (0.0, 1.0),
    (0.0, std::f64::consts::PI),
    (-2.0, 2.0),
    (0.0, std::f64::consts::PI),
    (-2.0, 2.0),
    (0.0, 1.0),
];

impl QLearningConfig {
    /// The study's settings (bugs fixed; see the module docs).
    pub fn paper() -> Self {
        // The study's index is int((x − lo)/(hi − lo) · 19): 20 bins whose last one only holds
        // x = hi exactly. Bins of width (hi − lo)/19 starting at lo, with the last clipped, are
        // the same map once indices are clipped into 0..=19.
        let features = PAPER_BOUNDS
            .iter()
            .enumerate()
            .map(|(index, &(low, high))| Feature { index, low, high: high + (high - low) / 19.0, bins: 20 })
            .collect();
        Self { alpha: 0.1, gamma: 0.99, features, levels: 10, epsilon: Epsilon::Inverse { c: 0.004 } }
    }

    /// Our preset (see the module docs).
    pub fn tuned() -> Self {
        let f = |index, low, high, bins| Feature { index, low, high, bins };
        Self {
            alpha: 0.1,
            gamma: 0.99,
            features: vec![
                f(0, -0.3, 0.3, 3),  // hull angle
                f(1, -0.3, 0.3, 3),  // hull angular velocity
                f(2, 0.0, 0.5, 3),   // horizontal speed
                f(4, -0.4, 0.6, 3),  // hip 1 angle
                f(6, -0.2, 0.6, 3),  // knee 1 angle (+1)
                f(8, 0.0, 1.0, 2),   // leg 1 contact
                f(9, -0.4, 0.6, 3),  // hip 2 angle
                f(11, -0.2, 0.6, 3), // knee 2 angle (+1)
                f(13, 0.0, 1.0, 2),  // leg 2 contact
            ],
            levels: 3,
            epsilon: Epsilon::Exponential { start: 1.0, end: 0.05, decay: 0.995 },
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        check_knobs("", KNOBS, self)?;
        if self.features.is_empty() || self.features.len() > 16 {
            return Err(format!("features: need 1 to 16, got {}", self.features.len()));
        }
        let mut bits = 0u32;
        for (i, f) in self.features.iter().enumerate() {
            check_knobs(&format!("features[{i}]"), FEATURE_KNOBS, f)?;
            if !(f.low.is_finite() && f.high.is_finite() && f.low < f.high) {
                return Err(format!("features[{i}]: need finite low < high, got {} and {}", f.low, f.high));
            }
            bits += usize::BITS - (f.bins - 1).leading_zeros();
        }
        if bits > 128 {
            return Err(format!("features: the state needs {bits} bits, more than the 128 a key holds"));
        }
        let table = match self.epsilon {
            Epsilon::Inverse { .. } => INVERSE_EPSILON_KNOBS,
            Epsilon::Exponential { .. } => EXPONENTIAL_EPSILON_KNOBS,
        };
        check_knobs("epsilon", table, &self.epsilon)
    }

    pub fn actions(&self) -> usize {
        self.levels.pow(ACT_DIM as u32)
    }

    /// ε for a 1-based episode number.
    pub fn epsilon_at(&self, episode: u64) -> f64 {
        match self.epsilon {
            Epsilon::Inverse { c } => (c / episode.max(1) as f64).min(1.0),
            Epsilon::Exponential { start, end, decay } => {
                end.max(start * libm::pow(decay, (episode.max(1) - 1) as f64))
            }
        }
    }
}

/// Everything a Q-learning run is, for a checkpoint.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct QState {
    pub table: PolicyData,
    pub pool: PoolState,
    pub rng: Rng,
    pub iteration: u64,
}

/// A Q-learning run in progress.
pub struct QLearning {
    pub config: QLearningConfig,
    policy: TabularPolicy,
    pool: EnvPool,
    rng: Rng,
    /// Iterations are episodes.
    iteration: u64,
    clock: RunClock,
}

impl QLearning {
    pub fn new(config: QLearningConfig, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        config.validate()?;
        if config.actions() > u16::MAX as usize + 1 {
            return Err("levels: too many joint actions".into());
        }
        let discretizer = Discretizer { features: config.features.clone(), levels: config.levels };
        Ok(Self {
            policy: TabularPolicy { discretizer, table: QTable::new(config.actions()) },
            pool: EnvPool::new(env, 1, seed)?,
            rng: Rng::new(seed ^ 0x5eed_0003),
            iteration: 0,
            clock: RunClock::default(),
            config,
        })
    }

    pub fn set_clock(&mut self, clock: Clock) {
        self.clock.set(clock, self.pool.global_step);
    }

    pub fn global_step(&self) -> u64 {
        self.pool.global_step
    }

    pub fn env_pool(&mut self) -> &mut EnvPool {
        &mut self.pool
    }

    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// α, γ and ε can change mid-run; the discretisation is fixed for a run.
    pub fn set_config(&mut self, config: QLearningConfig) -> Result<(), String> {
        config.validate()?;
        if config.features != self.config.features || config.levels != self.config.levels {
            return Err("features and levels are fixed for a run: restart to change them".into());
        }
        self.config = config;
        Ok(())
    }

    pub fn policy(&self) -> Policy {
        Policy::Tabular(self.policy.clone())
    }

    pub fn table(&self) -> &QTable {
        &self.policy.table
    }

    /// The run's whole state, for a checkpoint: the table (in the policy file's encoding), the
    /// env mid-episode, the random stream and the episode count.
    pub fn state(&self) -> Result<QState, String> {
        Ok(QState {
            table: PolicyData::from_policy(&self.policy())?,
            pool: self.pool.snapshot(),
            rng: self.rng.clone(),
            iteration: self.iteration,
        })
    }

    /// The run of `config` on `env` as `state` left it.
    pub fn restore(config: QLearningConfig, env: &EnvConfig, state: &QState) -> Result<Self, String> {
        let mut run = Self::new(config, env, state.pool.run_seed)?;
        let Policy::Tabular(policy) = state.table.to_policy()? else {
            return Err("a Q-learning checkpoint holds a table, not a network".into());
        };
        if policy.discretizer != run.policy.discretizer || policy.table.actions != run.policy.table.actions {
            return Err("the checkpoint's table was made with other features or levels than the config's".into());
        }
        if state.pool.envs.len() != 1 {
            return Err(format!("a Q-learning checkpoint has one env, not {}", state.pool.envs.len()));
        }
        run.policy = policy;
        run.pool = EnvPool::restore(env, &state.pool)?;
        run.rng = state.rng.clone();
        run.iteration = state.iteration;
        Ok(run)
    }

    /// As `train`, but also stops once `iterations` iterations (episodes) have been completed.
    pub fn train_until(&mut self, env_steps: u64, iterations: u64) -> Result<TrainReport, String> {
        let mut report = TrainReport::default();
        let start = self.pool.global_step;
        while self.pool.global_step < start + env_steps && self.iteration < iterations {
            // --- ε-greedy: the action is drawn once, and that action is the one updated ---
            let t0 = self.clock.now();
            let disc = &self.policy.discretizer;
            let key = disc.key(self.pool.obs(0));
            let eps = self.config.epsilon_at(self.iteration + 1);
            let a = if self.rng.uniform01() < eps {
                ((self.rng.uniform01() * self.config.actions() as f64) as usize).min(self.config.actions() - 1)
            } else {
                self.policy.table.best(key).0
            };
            let action = disc.action(a);
            let t1 = self.clock.now();
            let s = self.pool.step(0, &action, self.iteration).map_err(|e| e.to_string())?;
            let t2 = self.clock.now();

            // --- update: Q(s,a) += α (r + γ max Q(s') − Q(s,a)); no future after a fall ---
            let future = if s.step.terminated {
                0.0
            } else {
                self.policy.table.best(self.policy.discretizer.key(&s.step.obs)).1 as f64
            };
            let q = self.policy.table.get(key, a) as f64;
            let target = s.step.reward + self.config.gamma * future;
            self.policy.table.set(key, a, (q + self.config.alpha * (target - q)) as f32);
            self.clock.timings += Timings { policy: t1 - t0, env: t2 - t1, update: self.clock.now() - t2 };

            // --- record metrics: one iteration per episode ---
            if let Some(rec) = s.finished {
                let mut metrics = IterationMetrics {
                    iteration: self.iteration,
                    global_step: self.pool.global_step,
                    episodes: 1,
                    episodic_return_mean: Some(rec.episodic_return),
                    episodic_return_max: Some(rec.episodic_return),
                    episodic_length_mean: Some(rec.episodic_length as f64),
                    learning_rate: self.config.alpha,
                    epsilon: Some(eps),
                    states: Some(self.policy.table.rows.len() as u64),
                    ..IterationMetrics::default()
                };
                self.clock.end_iteration(self.clock.now(), self.pool.global_step, &mut metrics);
                report.iterations.push(metrics);
                report.episodes.push(rec);
                self.iteration += 1;
            }
        }
        report.env_steps = self.pool.global_step - start;
        Ok(report)
    }
}
