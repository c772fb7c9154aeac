//! The JavaScript surface: thin wasm-bindgen newtypes over the core (the core never mentions
//! wasm-bindgen), one file per class. Errors become JS exceptions with the core's message.
//!
//! - [`env`]: `WalkerEnv` (the bare environment) and `HeuristicController`.
//! - [`trainer`]: `Trainer`, one training run driven a slice at a time by a web worker.
//! - [`lens`]: `Lens`, the page's λ lens on a rollout a worker posted.
//! - [`shards`]: `EnvShard`, a helper worker's share of a run's envs (`Trainer.shareEnvs`).
//! - [`seed`]: `newSeed`, a fresh seed from the browser's crypto (getrandom).
//! - [`viewer`]: `Viewer`, the env the page watches, stepped by a policy or the keyboard.
//! - [`config`]: the knob tables, config validation, the study's values and rules, for the form.
//! - `gpu`: `GpuView`, the wgpu renderer on a canvas.
//! - [`kernels`]: the network's matrix product in SIMD128 intrinsics, installed by the classes
//!   that train or act (same bits as the portable build).
//! - [`diagnostics`]: checksums and benchmark loops for the tests and `scripts/bench_*.mjs`,
//!   not used by the page.

pub mod config;
pub mod diagnostics;
pub mod env;
#[cfg(feature = "gpu")]
mod gpu;
pub mod kernels;
pub mod lens;
pub mod seed;
pub mod shards;
pub mod trainer;
pub mod viewer;

pub use config::{check_config, form_fields, knobs, validate_config};
pub use diagnostics::{bench_random_steps, trajectory_checksum};
pub use env::{HeuristicController, WalkerEnv};
#[cfg(feature = "gpu")]
pub use gpu::GpuView;
pub use lens::Lens;
pub use seed::new_seed;
pub use shards::EnvShard;
pub use trainer::JsTrainer;
pub use viewer::Viewer;

use js_sys::{Object, Reflect};
use wasm_bindgen::prelude::*;

use crate::env::EnvConfig;

pub(crate) fn set(obj: &Object, key: &str, value: JsValue) {
    Reflect::set(obj, &JsValue::from_str(key), &value).expect("setting a property on a fresh object");
}

/// A JS number that must be a whole, non-negative seed.
pub(crate) fn seed(value: f64) -> Result<u64, JsError> {
    if value.is_finite() && value >= 0.0 && value.fract() == 0.0 && value <= 9_007_199_254_740_991.0 {
        Ok(value as u64)
    } else {
        Err(JsError::new(&format!("seed must be a whole number ≥ 0, got {value}")))
    }
}

pub(crate) fn js_err(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// A JSON object from JS; empty text is an empty object.
pub(crate) fn parse_json(text: &str, what: &str) -> Result<serde_json::Value, JsError> {
    if text.trim().is_empty() {
        return Ok(serde_json::Value::Object(Default::default()));
    }
    serde_json::from_str(text).map_err(|e| JsError::new(&format!("{what}: not JSON: {e}")))
}

/// The environment of the normal or the hardcore terrain.
pub(crate) fn env_config(hardcore: bool) -> EnvConfig {
    if hardcore {
        EnvConfig::hardcore()
    } else {
        EnvConfig::default()
    }
}
