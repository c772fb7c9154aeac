//! The JavaScript surface: thin wasm-bindgen newtypes over the core (the core never mentions
//! wasm-bindgen). Errors become JS exceptions with the core's message.

use js_sys::{Float32Array, Object, Reflect};
use wasm_bindgen::prelude::*;

use crate::env::episodes;
use crate::env::{BipedalWalker, EnvConfig, Heuristic, HeuristicParams};

fn set(obj: &Object, key: &str, value: JsValue) {
    Reflect::set(obj, &JsValue::from_str(key), &value).expect("setting a property on a fresh object");
}

/// A JS number that must be a whole, non-negative seed.
fn seed(value: f64) -> Result<u64, JsError> {
    if value.is_finite() && value >= 0.0 && value.fract() == 0.0 && value <= 9_007_199_254_740_991.0 {
        Ok(value as u64)
    } else {
        Err(JsError::new(&format!("seed must be a whole number ≥ 0, got {value}")))
    }
}

/// BipedalWalker-v3 for JavaScript: `new WalkerEnv(hardcore)`, `reset(seed)`, `step(action)`.
#[wasm_bindgen]
pub struct WalkerEnv {
    env: BipedalWalker,
}

#[wasm_bindgen]
impl WalkerEnv {
    #[wasm_bindgen(constructor)]
    pub fn new(hardcore: bool) -> WalkerEnv {
        let config = if hardcore { EnvConfig::hardcore() } else { EnvConfig::default() };
        WalkerEnv { env: BipedalWalker::new(config) }
    }

    /// Starts an episode; returns the 24-float observation.
    pub fn reset(&mut self, seed_value: f64) -> Result<Float32Array, JsError> {
        let obs = self.env.reset(seed(seed_value)?);
        Ok(Float32Array::from(&obs[..]))
    }

    /// One step. Returns `{ obs: Float32Array, reward, terminated, truncated }`; throws on an
    /// action that is not 4 finite numbers (the episode is left untouched).
    pub fn step(&mut self, action: &[f32]) -> Result<Object, JsError> {
        let action: [f32; 4] = action
            .try_into()
            .map_err(|_| JsError::new(&format!("action must have 4 numbers, got {}", action.len())))?;
        let step = self.env.step(&action).map_err(|e| JsError::new(&e.to_string()))?;
        let out = Object::new();
        set(&out, "obs", Float32Array::from(&step.obs[..]).into());
        set(&out, "reward", step.reward.into());
        set(&out, "terminated", step.terminated.into());
        set(&out, "truncated", step.truncated.into());
        Ok(out)
    }

    /// Hull origin x in metres (distance walked is this minus the start).
    #[wasm_bindgen(getter, js_name = hullX)]
    pub fn hull_x(&self) -> f32 {
        self.env.hull_position()[0]
    }

    /// Steps taken in this episode.
    #[wasm_bindgen(getter)]
    pub fn steps(&self) -> u32 {
        self.env.steps()
    }
}

/// Gymnasium's heuristic controller; `tuned` picks the constants re-tuned for this physics.
#[wasm_bindgen]
pub struct HeuristicController {
    inner: Heuristic,
}

#[wasm_bindgen]
impl HeuristicController {
    #[wasm_bindgen(constructor)]
    pub fn new(tuned: bool) -> HeuristicController {
        let params = if tuned { HeuristicParams::tuned() } else { HeuristicParams::published() };
        HeuristicController { inner: Heuristic::new(params) }
    }

    /// The action for a 24-float observation.
    pub fn act(&mut self, obs: &[f32]) -> Result<Float32Array, JsError> {
        let obs: [f32; 24] = obs
            .try_into()
            .map_err(|_| JsError::new(&format!("observation must have 24 numbers, got {}", obs.len())))?;
        Ok(Float32Array::from(&self.inner.act(&obs)[..]))
    }

    /// Start of a new episode.
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}

/// The trajectory fingerprint of [`episodes::trajectory_checksum`], as a hex string (u64 does
/// not fit a JS number).
#[wasm_bindgen(js_name = trajectoryChecksum)]
pub fn trajectory_checksum(hardcore: bool, seed_value: f64, steps: u32) -> Result<String, JsError> {
    let config = if hardcore { EnvConfig::hardcore() } else { EnvConfig::default() };
    Ok(format!("{:016x}", episodes::trajectory_checksum(&config, seed(seed_value)?, steps)))
}

/// Runs `steps` env steps with uniform random actions (resets included) inside wasm, for the
/// throughput benchmark (`scripts/bench_wasm.mjs` times the call). Returns the episodes begun.
#[wasm_bindgen(js_name = benchRandomSteps)]
pub fn bench_random_steps(hardcore: bool, steps: u32) -> u32 {
    let config = if hardcore { EnvConfig::hardcore() } else { EnvConfig::default() };
    let mut env = BipedalWalker::new(config);
    episodes::random_steps(&mut env, steps, 12345)
}
