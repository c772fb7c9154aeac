//! The JavaScript surface: thin wasm-bindgen newtypes over the core (the core never mentions
//! wasm-bindgen). Errors become JS exceptions with the core's message.

#[cfg(feature = "gpu")]
mod gpu;
#[cfg(feature = "gpu")]
pub use gpu::GpuView;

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

// ---------------------------------------------------------------------------------------------
// Training, the viewer and the config surface (the playground drives these from web workers).

use js_sys::{Float64Array, Uint32Array, Uint8Array};

use crate::algo::policy_file::PolicyFile;
use crate::algo::{Algo, AlgoConfig, Policy, Preset, TrainReport, Trainer};
use crate::env::Observation;

pub(crate) fn js_err(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

fn parse_json(text: &str, what: &str) -> Result<serde_json::Value, JsError> {
    if text.trim().is_empty() {
        return Ok(serde_json::Value::Object(Default::default()));
    }
    serde_json::from_str(text).map_err(|e| JsError::new(&format!("{what}: not JSON: {e}")))
}

fn env_config(hardcore: bool) -> EnvConfig {
    if hardcore {
        EnvConfig::hardcore()
    } else {
        EnvConfig::default()
    }
}

/// A training run: `new Trainer(algo, preset, overridesJson, hardcore, seed)`, then
/// `train(envSteps)` a slice at a time. After each slice the finished episodes are read as typed
/// arrays (`episodeReturns()`, …) and finished iterations as a small JSON array.
#[wasm_bindgen(js_name = Trainer)]
pub struct JsTrainer {
    inner: Trainer,
    preset: Preset,
    env: EnvConfig,
    seed: u64,
    last: TrainReport,
}

#[wasm_bindgen(js_class = Trainer)]
impl JsTrainer {
    /// `algo`: "q-learning" | "a2c" | "ppo"; `preset`: "paper" | "tuned"; `overrides`: a JSON
    /// object of config fields (may be empty). Throws with the offending field's name.
    #[wasm_bindgen(constructor)]
    pub fn new(
        algo: &str,
        preset: &str,
        overrides: &str,
        hardcore: bool,
        seed_value: f64,
    ) -> Result<JsTrainer, JsError> {
        let (algo, preset) = (Algo::parse(algo).map_err(js_err)?, Preset::parse(preset).map_err(js_err)?);
        let config = AlgoConfig::from_preset(algo, preset, &parse_json(overrides, "config")?).map_err(js_err)?;
        let env = env_config(hardcore);
        let seed = seed(seed_value)?;
        let mut inner = Trainer::new(&config, &env, seed).map_err(js_err)?;
        inner.set_clock(Box::new(|| js_sys::Date::now() / 1000.0));
        Ok(JsTrainer { inner, preset, env, seed, last: TrainReport::default() })
    }

    /// Trains for at least `env_steps` more env steps; returns how many episodes ended.
    pub fn train(&mut self, env_steps: u32) -> Result<u32, JsError> {
        self.last = self.inner.train(env_steps as u64).map_err(js_err)?;
        Ok(self.last.episodes.len() as u32)
    }

    /// Trains until the current iteration (rollout and update) is complete; returns how many
    /// episodes ended. For benchmarks that must count only steps already learned from.
    #[wasm_bindgen(js_name = trainIteration)]
    pub fn train_iteration(&mut self) -> Result<u32, JsError> {
        let next = self.inner.iteration() + 1;
        self.last = self.inner.train_until(u64::MAX / 2, next).map_err(js_err)?;
        Ok(self.last.episodes.len() as u32)
    }

    /// Returns of the episodes that ended in the last slice.
    #[wasm_bindgen(js_name = episodeReturns)]
    pub fn episode_returns(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.episodic_return).collect();
        Float64Array::from(&v[..])
    }

    #[wasm_bindgen(js_name = episodeLengths)]
    pub fn episode_lengths(&self) -> Uint32Array {
        let v: Vec<u32> = self.last.episodes.iter().map(|e| e.episodic_length).collect();
        Uint32Array::from(&v[..])
    }

    /// The run's env step count when each episode ended.
    #[wasm_bindgen(js_name = episodeSteps)]
    pub fn episode_steps(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.global_step as f64).collect();
        Float64Array::from(&v[..])
    }

    /// The iteration each episode was collected in.
    #[wasm_bindgen(js_name = episodeIterations)]
    pub fn episode_iterations(&self) -> Float64Array {
        let v: Vec<f64> = self.last.episodes.iter().map(|e| e.iteration as f64).collect();
        Float64Array::from(&v[..])
    }

    /// 1 where the episode ended in a fall (not the time limit).
    #[wasm_bindgen(js_name = episodeFell)]
    pub fn episode_fell(&self) -> Uint8Array {
        let v: Vec<u8> = self.last.episodes.iter().map(|e| e.terminated as u8).collect();
        Uint8Array::from(&v[..])
    }

    /// Iterations finished in the last slice (CleanRL's metric names), as a JSON array.
    #[wasm_bindgen(js_name = iterationsJson)]
    pub fn iterations_json(&self) -> String {
        serde_json::to_string(&self.last.iterations).expect("metrics serialise")
    }

    /// Changes knobs mid-run (a JSON object merged into the current config), keeping the
    /// weights. Throws, changing nothing, if a value is invalid or would change the networks.
    #[wasm_bindgen(js_name = setConfig)]
    pub fn set_config(&mut self, overrides: &str) -> Result<(), JsError> {
        let next = self.inner.config().with_overrides(&parse_json(overrides, "config")?).map_err(js_err)?;
        self.inner.set_config(&next).map_err(js_err)
    }

    /// The full current config as JSON.
    #[wasm_bindgen(js_name = configJson)]
    pub fn config_json(&self) -> String {
        self.inner.config().to_json().to_string()
    }

    /// The current policy as a policy file (the CLI's format), for the viewer or a download.
    #[wasm_bindgen(js_name = exportPolicy)]
    pub fn export_policy(&self) -> Result<String, JsError> {
        Ok(PolicyFile::from_trainer(&self.inner, Some(self.preset), &self.env, self.seed).map_err(js_err)?.to_json())
    }

    #[wasm_bindgen(getter, js_name = globalStep)]
    pub fn global_step(&self) -> f64 {
        self.inner.global_step() as f64
    }

    #[wasm_bindgen(getter)]
    pub fn iteration(&self) -> f64 {
        self.inner.iteration() as f64
    }
}

/// What the page watches: an env stepped in real time by a policy's mean action (or by actions
/// from JS, e.g. the keyboard), restarting itself when an episode ends.
#[wasm_bindgen]
pub struct Viewer {
    env: BipedalWalker,
    policy: Option<Policy>,
    obs: Observation,
    episode_return: f64,
    seed: u64,
}

#[wasm_bindgen]
impl Viewer {
    #[wasm_bindgen(constructor)]
    pub fn new(hardcore: bool, seed_value: f64) -> Result<Viewer, JsError> {
        let seed = seed(seed_value)?;
        let mut env = BipedalWalker::new(env_config(hardcore));
        let obs = env.reset(seed);
        Ok(Viewer { env, policy: None, obs, episode_return: 0.0, seed })
    }

    /// Loads a policy file (from a trainer or a download); returns its algorithm. Throws on a
    /// corrupt or mismatched file, keeping the current policy.
    #[wasm_bindgen(js_name = loadPolicy)]
    pub fn load_policy(&mut self, json: &str) -> Result<String, JsError> {
        let file = PolicyFile::from_json(json).map_err(js_err)?;
        self.policy = Some(file.policy().map_err(js_err)?);
        Ok(file.algo.name().to_string())
    }

    #[wasm_bindgen(js_name = clearPolicy)]
    pub fn clear_policy(&mut self) {
        self.policy = None;
    }

    pub fn reset(&mut self, seed_value: f64) -> Result<(), JsError> {
        self.seed = seed(seed_value)?;
        self.obs = self.env.reset(self.seed);
        self.episode_return = 0.0;
        Ok(())
    }

    /// One env step: with `action` if it has 4 numbers (the keyboard), else the policy's mean
    /// action (zeros without a policy). Returns true if the episode ended; the next call starts
    /// the next seed's episode.
    pub fn step(&mut self, action: &[f32]) -> Result<bool, JsError> {
        let a: [f32; 4] = if action.len() == 4 {
            action.try_into().expect("4")
        } else if action.is_empty() {
            self.policy.as_ref().map_or([0.0; 4], |p| p.act(&self.obs))
        } else {
            return Err(JsError::new(&format!("action must have 4 numbers or none, got {}", action.len())));
        };
        let s = self.env.step(&a).map_err(js_err)?;
        self.episode_return += s.reward;
        self.obs = s.obs;
        if s.terminated || s.truncated {
            self.seed += 1;
            self.obs = self.env.reset(self.seed);
            self.episode_return = 0.0;
            return Ok(true);
        }
        Ok(false)
    }

    #[wasm_bindgen(getter, js_name = episodeReturn)]
    pub fn episode_return(&self) -> f64 {
        self.episode_return
    }

    #[wasm_bindgen(getter)]
    pub fn steps(&self) -> u32 {
        self.env.steps()
    }

    #[wasm_bindgen(getter)]
    pub fn seed(&self) -> f64 {
        self.seed as f64
    }

    #[wasm_bindgen(getter, js_name = hullX)]
    pub fn hull_x(&self) -> f32 {
        self.env.hull_position()[0]
    }

    /// The current observation (24 floats).
    pub fn observation(&self) -> Float32Array {
        Float32Array::from(&self.obs[..])
    }

    /// The scene to draw, packed as `Scene::pack` describes (world metres, Gymnasium's colours).
    pub fn scene(&self, lidar: bool, contacts: bool) -> Float32Array {
        let scene = crate::render::Scene::of(&self.env, crate::render::SceneOptions { lidar, contacts });
        Float32Array::from(&scene.pack()[..])
    }
}

/// A preset's full config as JSON (to fill the page's form).
#[wasm_bindgen(js_name = presetConfig)]
pub fn preset_config(algo: &str, preset: &str) -> Result<String, JsError> {
    let (algo, preset) = (Algo::parse(algo).map_err(js_err)?, Preset::parse(preset).map_err(js_err)?);
    Ok(AlgoConfig::preset(algo, preset).to_json().to_string())
}

/// Validates overrides on a preset; returns the merged config JSON or throws naming the field.
#[wasm_bindgen(js_name = validateConfig)]
pub fn validate_config(algo: &str, preset: &str, overrides: &str) -> Result<String, JsError> {
    let (algo, preset) = (Algo::parse(algo).map_err(js_err)?, Preset::parse(preset).map_err(js_err)?);
    let c = AlgoConfig::from_preset(algo, preset, &parse_json(overrides, "config")?).map_err(js_err)?;
    Ok(c.to_json().to_string())
}

/// The numeric knobs of an algorithm: name, range, description and both presets' values (JSON).
#[wasm_bindgen]
pub fn knobs(algo: &str) -> Result<String, JsError> {
    Ok(AlgoConfig::knobs_json(Algo::parse(algo).map_err(js_err)?).to_string())
}

/// GAE's weights (γλ)^l on the TD errors l steps ahead, l = 0..n (what λ means, for the page).
#[wasm_bindgen(js_name = gaeWeights)]
pub fn gae_weights(gamma: f64, lambda: f64, n: u32) -> Float32Array {
    let v: Vec<f32> = (0..n).map(|l| (gamma * lambda).powi(l as i32) as f32).collect();
    Float32Array::from(&v[..])
}

/// `algo::training_checksum` of the pinned run `index` (see `algo::checksum_runs`), as hex.
#[wasm_bindgen(js_name = trainingChecksum)]
pub fn training_checksum(index: usize) -> Result<String, JsError> {
    let runs = crate::algo::checksum_runs();
    let (_, config, steps) = runs.get(index).ok_or_else(|| JsError::new("no such checksum run"))?;
    Ok(format!("{:016x}", crate::algo::training_checksum(config, 1, *steps).map_err(js_err)?))
}
