//! `WalkerEnv` (BipedalWalker-v3 for JavaScript) and `HeuristicController` (Gymnasium's
//! scripted controller).

use js_sys::{Float32Array, Object};
use wasm_bindgen::prelude::*;

use super::{env_config, seed, set};
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::{Action, BipedalWalker, Heuristic, HeuristicParams, Observation};

/// BipedalWalker-v3 for JavaScript: `new WalkerEnv(hardcore)`, `reset(seed)`, `step(action)`.
#[wasm_bindgen]
pub struct WalkerEnv {
    env: BipedalWalker,
}

#[wasm_bindgen]
impl WalkerEnv {
    #[wasm_bindgen(constructor)]
    pub fn new(hardcore: bool) -> WalkerEnv {
        WalkerEnv { env: BipedalWalker::new(env_config(hardcore)) }
    }

    /// Starts an episode; returns the observation.
    pub fn reset(&mut self, seed_value: f64) -> Result<Float32Array, JsError> {
        let obs = self.env.reset(seed(seed_value)?);
        Ok(Float32Array::from(&obs[..]))
    }

    /// One step. Returns `{ obs: Float32Array, reward, terminated, truncated }`; throws on an
    /// action that is not 4 finite numbers (the episode is left untouched).
    pub fn step(&mut self, action: &[f32]) -> Result<Object, JsError> {
        let action: Action = action
            .try_into()
            .map_err(|_| JsError::new(&format!("action must have {ACT_DIM} numbers, got {}", action.len())))?;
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

    /// The action for an observation.
    pub fn act(&mut self, obs: &[f32]) -> Result<Float32Array, JsError> {
        let obs: Observation = obs
            .try_into()
            .map_err(|_| JsError::new(&format!("observation must have {OBS_DIM} numbers, got {}", obs.len())))?;
        Ok(Float32Array::from(&self.inner.act(&obs)[..]))
    }

    /// Start of a new episode.
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}
