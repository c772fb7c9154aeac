//! `Viewer`: the env the page watches, stepped in real time by a policy's mean action or by
//! actions from JS (the keyboard), restarting itself when an episode ends.

use js_sys::Float32Array;
use wasm_bindgen::prelude::*;

use super::{env_config, js_err, seed};
use crate::algo::policy_file::PolicyFile;
use crate::algo::Policy;
use crate::env::bipedal_walker::ACT_DIM;
use crate::env::{Action, BipedalWalker, Observation};
use crate::render::{Scene, SceneOptions};

#[wasm_bindgen]
pub struct Viewer {
    env: BipedalWalker,
    policy: Option<Policy>,
    obs: Observation,
    episode_return: f64,
    seed: u64,
    /// The hull's colour, if not Gymnasium's (`setHullColour`).
    hull: Option<[f32; 4]>,
}

#[wasm_bindgen]
impl Viewer {
    #[wasm_bindgen(constructor)]
    pub fn new(hardcore: bool, seed_value: f64) -> Result<Viewer, JsError> {
        let seed = seed(seed_value)?;
        let mut env = BipedalWalker::new(env_config(hardcore));
        let obs = env.reset(seed);
        Ok(Viewer { env, policy: None, obs, episode_return: 0.0, seed, hull: None })
    }

    /// Loads a policy file (from a trainer or a download); returns its algorithm. Throws on a
    /// corrupt or mismatched file, keeping the current policy.
    #[wasm_bindgen(js_name = loadPolicy)]
    pub fn load_policy(&mut self, json: &str) -> Result<String, JsError> {
        super::kernels::install();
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
        let a: Action = if let Ok(a) = action.try_into() {
            a
        } else if action.is_empty() {
            self.policy.as_ref().map_or([0.0; ACT_DIM], |p| p.act(&self.obs))
        } else {
            return Err(JsError::new(&format!("action must have {ACT_DIM} numbers or none, got {}", action.len())));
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

    /// The current observation.
    pub fn observation(&self) -> Float32Array {
        Float32Array::from(&self.obs[..])
    }

    /// The scene to draw, packed as `Scene::pack` describes (world metres, Gymnasium's colours).
    pub fn scene(&self, lidar: bool, contacts: bool) -> Float32Array {
        let scene = Scene::of(&self.env, SceneOptions { lidar, contacts, hull: self.hull });
        Float32Array::from(&scene.pack()[..])
    }

    /// Paints the hull in a CSS hex colour (`#1f77b4`: a run's colour on the chart), or in
    /// Gymnasium's purple again for an empty string. Throws on anything else, naming it.
    #[wasm_bindgen(js_name = setHullColour)]
    pub fn set_hull_colour(&mut self, css: &str) -> Result<(), JsError> {
        self.hull = if css.is_empty() { None } else { Some(hex_colour(css)?) };
        Ok(())
    }
}

/// `#rrggbb` as an opaque RGBA colour.
fn hex_colour(css: &str) -> Result<[f32; 4], JsError> {
    let bad = || JsError::new(&format!("hull colour: \"{css}\" is not a colour like #1f77b4"));
    let hex =
        css.strip_prefix('#').filter(|h| h.len() == 6 && h.bytes().all(|b| b.is_ascii_hexdigit())).ok_or_else(bad)?;
    let channel = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map(|v| v as f32 / 255.0).map_err(|_| bad());
    Ok([channel(0)?, channel(2)?, channel(4)?, 1.0])
}

impl Viewer {
    /// The env, for the renderer (a Rust-only helper, not part of the JS surface).
    pub(crate) fn env(&self) -> &BipedalWalker {
        &self.env
    }

    /// The hull's colour, if set (for the renderer).
    pub(crate) fn hull(&self) -> Option<[f32; 4]> {
        self.hull
    }
}
