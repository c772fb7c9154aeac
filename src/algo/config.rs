//! Which algorithm, which preset, and the full configuration of a run: presets with JSON
//! overrides on top, validated against the knob tables; the study's swept values; the names
//! the CLI's flags and the page's fields map to.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::a2c::A2cConfig;
use super::actor_critic;
use super::ppo::PpoConfig;
use super::q_learning::{self, QLearningConfig};
use crate::knobs::Knob;

/// The study's λ values (A2C, PPO), swept by `wl sweep`, `wl report` and the page's λ sweep.
pub const STUDY_LAMBDAS: [f64; 6] = [0.50, 0.70, 0.90, 0.95, 0.97, 0.99];
/// The study's learning rates α (Q-learning).
pub const STUDY_ALPHAS: [f64; 8] = [1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.5, 0.7, 0.9];

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    QLearning,
    A2c,
    Ppo,
}

impl Algo {
    pub const ALL: [Algo; 3] = [Algo::QLearning, Algo::A2c, Algo::Ppo];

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

    /// The knob behind "the learning rate" (the CLI's `--lr`, the page's field): the actor's
    /// for A2C and PPO, α for Q-learning.
    pub fn learning_rate_knob(self) -> &'static str {
        match self {
            Algo::QLearning => "alpha",
            Algo::A2c | Algo::Ppo => "actor_lr",
        }
    }

    /// The knob behind GAE's λ; Q-learning has none.
    pub fn lambda_knob(self) -> Option<&'static str> {
        (self != Algo::QLearning).then_some("lambda")
    }

    /// The parameter the study sweeps and its values: λ for A2C and PPO, α for Q-learning.
    pub fn study_sweep(self) -> (&'static str, &'static [f64]) {
        match self {
            Algo::QLearning => ("alpha", &STUDY_ALPHAS),
            Algo::A2c | Algo::Ppo => ("lambda", &STUDY_LAMBDAS),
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

/// `AlgoConfig` ↔ each algorithm's own config (the trainer dispatches through these).
macro_rules! config_conversions {
    ($($variant:ident($config:ty)),*) => {$(
        impl From<$config> for AlgoConfig {
            fn from(c: $config) -> Self {
                AlgoConfig::$variant(c)
            }
        }
        impl TryFrom<AlgoConfig> for $config {
            type Error = String;
            fn try_from(c: AlgoConfig) -> Result<Self, String> {
                match c {
                    AlgoConfig::$variant(c) => Ok(c),
                    other => Err(format!(
                        "a run's algorithm cannot change ({} to {}): restart instead",
                        Algo::$variant.name(),
                        other.algo().name()
                    )),
                }
            }
        }
    )*};
}
config_conversions!(QLearning(QLearningConfig), A2c(A2cConfig), Ppo(PpoConfig));

impl AlgoConfig {
    pub fn preset(algo: Algo, preset: Preset) -> Self {
        match (algo, preset) {
            (Algo::QLearning, Preset::Paper) => QLearningConfig::paper().into(),
            (Algo::QLearning, Preset::Tuned) => QLearningConfig::tuned().into(),
            (Algo::A2c, Preset::Paper) => A2cConfig::paper().into(),
            (Algo::A2c, Preset::Tuned) => A2cConfig::tuned().into(),
            (Algo::Ppo, Preset::Paper) => PpoConfig::paper().into(),
            (Algo::Ppo, Preset::Tuned) => PpoConfig::tuned().into(),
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
        let mut base = self.to_json();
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

    /// A whole config as files store it (`to_json`, beside its algorithm), validated.
    pub fn from_stored(algo: Algo, config: &Value) -> Result<Self, String> {
        let wrapped = serde_json::json!({ "algo": algo, "config": config });
        let c: AlgoConfig = serde_json::from_value(wrapped).map_err(|e| format!("config: {e}"))?;
        c.validate()?;
        Ok(c)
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
    pub fn knobs(algo: Algo) -> Vec<Knob> {
        match algo {
            Algo::QLearning => q_learning::KNOBS.to_vec(),
            Algo::A2c => [actor_critic::KNOBS, super::a2c::KNOBS].concat(),
            Algo::Ppo => [actor_critic::KNOBS, super::ppo::KNOBS].concat(),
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
                    // The knob the study swept: the values it tried.
                    let (param, values) = algo.study_sweep();
                    if k.name == param {
                        o["study"] = serde_json::json!(values);
                    }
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

/// The override key a config error is about, if any: the field the message names right after
/// `"<algo> config: "` (as `with_overrides` and `validate` write them), matched by name.
pub fn error_field<'a>(message: &str, keys: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let rest = message.split_once(" config: ")?.1;
    let named = rest.split([' ', ':', '.', '[']).next()?;
    keys.into_iter().find(|k| *k == named)
}

/// Recursively merges `patch` into `base` (objects merged key by key, anything else replaced).
pub fn merge(base: &mut Value, patch: &Value) {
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
