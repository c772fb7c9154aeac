//! Fingerprints of short training runs: the golden checksums that pin the learners' exact bits
//! natively and in wasm (`tests/determinism.rs`, `tests/wasm.rs`, `tests/common/golden.rs`).

use serde_json::json;

use super::config::{Algo, AlgoConfig, Preset};
use super::policy_file::PolicyFile;
use super::trainer::Trainer;
use crate::env::EnvConfig;
use crate::hash::Fnv1a;

/// A short run's fingerprint: FNV-1a over its policy file and the returns of its episodes.
/// The same seed must give the same value natively and in wasm.
pub fn training_checksum(config: &AlgoConfig, seed: u64, env_steps: u64) -> Result<u64, String> {
    let env = EnvConfig::default();
    let mut t = Trainer::new(config, &env, seed)?;
    let report = t.train(env_steps)?;
    let file = PolicyFile::from_trainer(&t, None, &env, seed)?;
    let mut h = Fnv1a::new();
    h.eat(file.to_json().as_bytes());
    for e in &report.episodes {
        h.eat(&e.episodic_return.to_bits().to_le_bytes());
    }
    Ok(h.value())
}

/// The three small runs whose [`training_checksum`]s are pinned natively and in wasm.
pub fn checksum_runs() -> Vec<(&'static str, AlgoConfig, u64)> {
    let with = |algo, preset, overrides| AlgoConfig::from_preset(algo, preset, &overrides).expect("valid");
    vec![
        ("ppo-tuned", with(Algo::Ppo, Preset::Tuned, json!({ "rollout_steps": 16 })), 1500),
        ("a2c-paper", with(Algo::A2c, Preset::Paper, json!({ "rollout_steps": 300 })), 1500),
        ("q-learning-paper", AlgoConfig::preset(Algo::QLearning, Preset::Paper), 1500),
    ]
}
