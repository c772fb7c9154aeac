//! The study's three algorithms, one file each, and what they share.
//!
//! - [`q_learning`]: tabular Q-learning on a discretised state.
//! - [`a2c`]: advantage actor-critic with GAE.
//! - [`ppo`]: proximal policy optimisation with GAE.
//! - Shared: [`rollout`] (buffer + GAE), [`normalizer`] (observations, rewards), [`envs`] (the
//!   environment pool and training seeds), [`nets`] (actor/critic configs), [`metrics`].
//!
//! Every trainer is step-driven and resumable: `train(env_steps)` runs a slice and returns the
//! episodes and iterations it finished, so the CLI (run to the end) and a browser worker (a
//! slice per message) share one code path. [`Trainer`] wraps the three behind one surface.
//! Configs are serde structs; [`AlgoConfig::from_preset`] layers a JSON object of overrides on
//! a preset, and every config validates its ranges before a run starts or changes.

pub mod a2c;
pub mod envs;
pub mod metrics;
pub mod nets;
pub mod normalizer;
pub mod policy_file;
pub mod ppo;
pub mod q_learning;
pub mod rollout;

use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use a2c::{A2c, A2cConfig};
pub use metrics::{Clock, EpisodeRecord, IterationMetrics, Timings, TrainReport};
pub use ppo::{Ppo, PpoConfig};
pub use q_learning::{QLearning, QLearningConfig};

use crate::env::bipedal_walker::ACT_DIM;
use crate::env::episodes::{self, EpisodeReport};
use crate::env::{Action, BipedalWalker, EnvConfig, Observation};
use crate::nn::Mlp;
use normalizer::ObsNormalizer;
use q_learning::TabularPolicy;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    QLearning,
    A2c,
    Ppo,
}

impl Algo {
    pub fn name(self) -> &'static str {
        match self {
            Algo::QLearning => "q-learning",
            Algo::A2c => "a2c",
            Algo::Ppo => "ppo",
        }
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "q-learning" | "q_learning" | "qlearning" => Ok(Algo::QLearning),
            "a2c" => Ok(Algo::A2c),
            "ppo" => Ok(Algo::Ppo),
            _ => Err(format!("unknown algorithm {s:?}: expected q-learning, a2c or ppo")),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// The study's settings, its bugs fixed.
    Paper,
    /// Ours, for learning to walk.
    Tuned,
}

impl Preset {
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Tuned => "tuned",
        }
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "paper" => Ok(Preset::Paper),
            "tuned" => Ok(Preset::Tuned),
            _ => Err(format!("unknown preset {s:?}: expected paper or tuned")),
        }
    }
}

/// One algorithm's full configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "algo", content = "config", rename_all = "kebab-case")]
pub enum AlgoConfig {
    QLearning(QLearningConfig),
    A2c(A2cConfig),
    Ppo(PpoConfig),
}

impl AlgoConfig {
    pub fn preset(algo: Algo, preset: Preset) -> Self {
        match (algo, preset) {
            (Algo::QLearning, Preset::Paper) => AlgoConfig::QLearning(QLearningConfig::paper()),
            (Algo::QLearning, Preset::Tuned) => AlgoConfig::QLearning(QLearningConfig::tuned()),
            (Algo::A2c, Preset::Paper) => AlgoConfig::A2c(A2cConfig::paper()),
            (Algo::A2c, Preset::Tuned) => AlgoConfig::A2c(A2cConfig::tuned()),
            (Algo::Ppo, Preset::Paper) => AlgoConfig::Ppo(PpoConfig::paper()),
            (Algo::Ppo, Preset::Tuned) => AlgoConfig::Ppo(PpoConfig::tuned()),
        }
    }

    /// A preset with `overrides` (a JSON object of fields, nested objects merged) on top,
    /// validated. Unknown fields and out-of-range values are refused with the field's name.
    pub fn from_preset(algo: Algo, preset: Preset, overrides: &Value) -> Result<Self, String> {
        Self::preset(algo, preset).with_overrides(overrides)
    }

    pub fn with_overrides(&self, overrides: &Value) -> Result<Self, String> {
        if !overrides.is_object() && !overrides.is_null() {
            return Err("config overrides must be a JSON object".into());
        }
        let algo = self.algo();
        let mut base = match self {
            AlgoConfig::QLearning(c) => serde_json::to_value(c),
            AlgoConfig::A2c(c) => serde_json::to_value(c),
            AlgoConfig::Ppo(c) => serde_json::to_value(c),
        }
        .expect("configs serialise");
        merge(&mut base, overrides);
        let bad = |e: serde_path_to_error::Error<serde_json::Error>| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            if path == "." {
                format!("{} config: {inner}", algo.name())
            } else {
                format!("{} config: {path}: {inner}", algo.name())
            }
        };
        let config = match algo {
            Algo::QLearning => AlgoConfig::QLearning(serde_path_to_error::deserialize(base).map_err(bad)?),
            Algo::A2c => AlgoConfig::A2c(serde_path_to_error::deserialize(base).map_err(bad)?),
            Algo::Ppo => AlgoConfig::Ppo(serde_path_to_error::deserialize(base).map_err(bad)?),
        };
        config.validate()?;
        Ok(config)
    }

    pub fn algo(&self) -> Algo {
        match self {
            AlgoConfig::QLearning(_) => Algo::QLearning,
            AlgoConfig::A2c(_) => Algo::A2c,
            AlgoConfig::Ppo(_) => Algo::Ppo,
        }
    }

    pub fn validate(&self) -> Result<(), String> {
        match self {
            AlgoConfig::QLearning(c) => c.validate(),
            AlgoConfig::A2c(c) => c.validate(),
            AlgoConfig::Ppo(c) => c.validate(),
        }
        .map_err(|e| format!("{} config: {e}", self.algo().name()))
    }

    /// The numeric knobs of an algorithm's config, with their ranges.
    pub fn knobs(algo: Algo) -> &'static [Knob] {
        match algo {
            Algo::QLearning => q_learning::KNOBS,
            Algo::A2c => a2c::KNOBS,
            Algo::Ppo => ppo::KNOBS,
        }
    }

    /// The knobs with both presets' values, as JSON (for the page's form and `config --knobs`).
    pub fn knobs_json(algo: Algo) -> Value {
        let paper = Self::preset(algo, Preset::Paper).to_json();
        let tuned = Self::preset(algo, Preset::Tuned).to_json();
        Value::Array(
            Self::knobs(algo)
                .iter()
                .map(|k| {
                    let mut o = serde_json::to_value(k).expect("knob");
                    o["paper"] = paper.get(k.name).cloned().unwrap_or(Value::Null);
                    o["tuned"] = tuned.get(k.name).cloned().unwrap_or(Value::Null);
                    o
                })
                .collect(),
        )
    }

    /// The config as a JSON object (for files, the UI and `--set`).
    pub fn to_json(&self) -> Value {
        match self {
            AlgoConfig::QLearning(c) => serde_json::to_value(c),
            AlgoConfig::A2c(c) => serde_json::to_value(c),
            AlgoConfig::Ppo(c) => serde_json::to_value(c),
        }
        .expect("configs serialise")
    }
}

/// Recursively merges `patch` into `base` (objects merged key by key, anything else replaced).
fn merge(base: &mut Value, patch: &Value) {
    match (base, patch) {
        (Value::Object(b), Value::Object(p)) => {
            for (k, v) in p {
                match b.get_mut(k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (b, p) if !p.is_null() => *b = p.clone(),
        _ => {}
    }
}

/// One numeric knob of a config: its JSON field, valid range and a one-line description.
/// The tables (`PPO_KNOBS`, …) are the single source of truth for ranges: `validate` checks
/// them, and the page and `config --knobs` show them.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Knob {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    pub min_inclusive: bool,
    pub max_inclusive: bool,
    /// Whole numbers only.
    pub integer: bool,
    /// May be absent (`null`: e.g. no critic gradient clip).
    pub optional: bool,
    pub doc: &'static str,
}

impl Knob {
    pub const fn real(
        name: &'static str,
        min: f64,
        max: f64,
        min_inclusive: bool,
        max_inclusive: bool,
        doc: &'static str,
    ) -> Self {
        Self { name, min, max, min_inclusive, max_inclusive, integer: false, optional: false, doc }
    }

    pub const fn optional(self) -> Self {
        Self { optional: true, ..self }
    }

    pub const fn int(name: &'static str, min: f64, max: f64, doc: &'static str) -> Self {
        Self { name, min, max, min_inclusive: true, max_inclusive: true, integer: true, optional: false, doc }
    }

    pub fn check(&self, v: f64) -> Result<(), String> {
        check_range(self.name, v, self.min, self.max, self.min_inclusive, self.max_inclusive)?;
        if self.integer && v.fract() != 0.0 {
            return Err(format!("{} must be a whole number, got {v}", self.name));
        }
        Ok(())
    }
}

/// Checks every knob of a serialised config. A NaN or infinity serialises as `null`, so `null`
/// is accepted only for optional knobs.
pub(crate) fn check_knobs(knobs: &[Knob], config: &impl Serialize) -> Result<(), String> {
    let v = serde_json::to_value(config).map_err(|e| e.to_string())?;
    for k in knobs {
        match v.get(k.name) {
            Some(Value::Null) if k.optional => {}
            Some(x) => k.check(x.as_f64().ok_or_else(|| format!("{} must be a finite number", k.name))?)?,
            None => return Err(format!("{} is missing", k.name)),
        }
    }
    Ok(())
}

/// `name` must lie in [lo, hi] (ends open unless `lo_closed` / `hi_closed`) and be finite.
pub(crate) fn check_range(
    name: &str,
    v: f64,
    lo: f64,
    hi: f64,
    lo_closed: bool,
    hi_closed: bool,
) -> Result<(), String> {
    let ok = v.is_finite() && (if lo_closed { v >= lo } else { v > lo }) && (if hi_closed { v <= hi } else { v < hi });
    if ok {
        Ok(())
    } else {
        let (l, r) = (if lo_closed { '[' } else { '(' }, if hi_closed { ']' } else { ')' });
        Err(format!("{name} must be in {l}{lo}, {hi}{r}, got {v}"))
    }
}

/// A diverged policy (NaN weights) produces NaN actions: refuse them with a clear message.
pub(crate) fn check_finite_actions(actions: &[f32], step: u64) -> Result<(), String> {
    if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
        return Err(format!(
            "training diverged: the policy produced a non-finite action ({}) at env step {step}; \
             lower the learning rate or restart",
            actions[i]
        ));
    }
    Ok(())
}

/// A trained agent's deterministic policy: the Gaussian's mean action, or the table's greedy one.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one policy per run, never in a hot collection
pub enum Policy {
    Gaussian { obs_norm: Option<ObsNormalizer>, actor: Mlp, log_std: Vec<f32> },
    Tabular(TabularPolicy),
}

impl Policy {
    pub fn act(&self, obs: &Observation) -> Action {
        match self {
            Policy::Gaussian { obs_norm, actor, .. } => {
                let mut x = *obs;
                if let Some(norm) = obs_norm {
                    norm.normalize(obs, &mut x);
                }
                let mean = actor.infer(&x, 1);
                let mut a = [0.0f32; ACT_DIM];
                a.copy_from_slice(&mean[..ACT_DIM]);
                a
            }
            Policy::Tabular(t) => t.act(obs),
        }
    }
}

/// Deterministic evaluation: one episode per seed with the policy's mean (or greedy) action.
/// Evaluation seeds are small numbers; training episodes never use them (see [`envs`]).
pub fn evaluate(
    policy: &Policy,
    env: &mut BipedalWalker,
    seeds: impl IntoIterator<Item = u64>,
) -> Result<Vec<EpisodeReport>, String> {
    seeds
        .into_iter()
        .map(|seed| {
            episodes::try_run_episode(env, seed, |obs| policy.act(obs))
                .map_err(|e| format!("evaluation on seed {seed}: the policy produced a bad action: {e}"))
        })
        .collect()
}

/// A short run's fingerprint: FNV-1a over its policy file and the returns of its episodes.
/// The same seed must give the same value natively and in wasm (`tests/determinism.rs`,
/// `tests/wasm.rs`).
pub fn training_checksum(config: &AlgoConfig, seed: u64, env_steps: u64) -> Result<u64, String> {
    let env = EnvConfig::default();
    let mut t = Trainer::new(config, &env, seed)?;
    let report = t.train(env_steps)?;
    let file = policy_file::PolicyFile::from_trainer(&t, None, &env, seed)?;
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    eat(file.to_json().as_bytes());
    for e in &report.episodes {
        eat(&e.episodic_return.to_bits().to_le_bytes());
    }
    Ok(h)
}

/// The three small runs whose [`training_checksum`]s are pinned natively and in wasm.
pub fn checksum_runs() -> Vec<(&'static str, AlgoConfig, u64)> {
    let o = |v: serde_json::Value| v;
    vec![
        (
            "ppo-tuned",
            AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &o(serde_json::json!({ "rollout_steps": 16 })))
                .expect("valid"),
            1500,
        ),
        (
            "a2c-paper",
            AlgoConfig::from_preset(Algo::A2c, Preset::Paper, &o(serde_json::json!({ "rollout_steps": 300 })))
                .expect("valid"),
            1500,
        ),
        ("q-learning-paper", AlgoConfig::preset(Algo::QLearning, Preset::Paper), 1500),
    ]
}

/// How big a Q-table has grown.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QTableStats {
    /// States seen.
    pub states: usize,
    /// (state, action) values stored (the rest are 0).
    pub entries: usize,
    /// Heap bytes held by the table.
    pub bytes: usize,
    /// Joint actions per state.
    pub actions: usize,
}

/// Any of the three trainers behind one surface (the CLI and the wasm API drive this).
pub enum Trainer {
    QLearning(QLearning),
    A2c(A2c),
    Ppo(Ppo),
}

impl Trainer {
    pub fn new(config: &AlgoConfig, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        env.validate()?;
        Ok(match config {
            AlgoConfig::QLearning(c) => Trainer::QLearning(QLearning::new(c.clone(), env, seed)?),
            AlgoConfig::A2c(c) => Trainer::A2c(A2c::new(c.clone(), env, seed)?),
            AlgoConfig::Ppo(c) => Trainer::Ppo(Ppo::new(c.clone(), env, seed)?),
        })
    }

    /// Trains for (at least) `env_steps` more env steps: a slice of the run.
    pub fn train(&mut self, env_steps: u64) -> Result<TrainReport, String> {
        self.train_until(env_steps, u64::MAX)
    }

    /// As [`Trainer::train`], but also stops at the end of iteration `iterations`.
    pub fn train_until(&mut self, env_steps: u64, iterations: u64) -> Result<TrainReport, String> {
        match self {
            Trainer::QLearning(t) => t.train_until(env_steps, iterations),
            Trainer::A2c(t) => t.train_until(env_steps, iterations),
            Trainer::Ppo(t) => t.train_until(env_steps, iterations),
        }
    }

    pub fn set_clock(&mut self, clock: Clock) {
        match self {
            Trainer::QLearning(t) => t.set_clock(clock),
            Trainer::A2c(t) => t.set_clock(clock),
            Trainer::Ppo(t) => t.set_clock(clock),
        }
    }

    /// Changes knobs mid-run, keeping the weights (refused as a whole if anything is invalid).
    pub fn set_config(&mut self, config: &AlgoConfig) -> Result<(), String> {
        match (self, config) {
            (Trainer::QLearning(t), AlgoConfig::QLearning(c)) => t.set_config(c.clone()),
            (Trainer::A2c(t), AlgoConfig::A2c(c)) => t.set_config(c.clone()),
            (Trainer::Ppo(t), AlgoConfig::Ppo(c)) => t.set_config(c.clone()),
            _ => Err("a run's algorithm cannot change: restart instead".into()),
        }
    }

    pub fn config(&self) -> AlgoConfig {
        match self {
            Trainer::QLearning(t) => AlgoConfig::QLearning(t.config.clone()),
            Trainer::A2c(t) => AlgoConfig::A2c(t.config.clone()),
            Trainer::Ppo(t) => AlgoConfig::Ppo(t.config.clone()),
        }
    }

    pub fn policy(&self) -> Policy {
        match self {
            Trainer::QLearning(t) => t.policy(),
            Trainer::A2c(t) => t.policy(),
            Trainer::Ppo(t) => t.policy(),
        }
    }

    /// Q-learning's table size; `None` for A2C / PPO.
    pub fn table_stats(&self) -> Option<QTableStats> {
        match self {
            Trainer::QLearning(t) => Some(QTableStats {
                states: t.table().rows.len(),
                entries: t.table().entries(),
                bytes: t.table().bytes(),
                actions: t.table().actions,
            }),
            _ => None,
        }
    }

    pub fn global_step(&self) -> u64 {
        match self {
            Trainer::QLearning(t) => t.global_step(),
            Trainer::A2c(t) => t.global_step(),
            Trainer::Ppo(t) => t.global_step(),
        }
    }

    pub fn iteration(&self) -> u64 {
        match self {
            Trainer::QLearning(t) => t.iteration(),
            Trainer::A2c(t) => t.iteration(),
            Trainer::Ppo(t) => t.iteration(),
        }
    }
}
