//! `Lens`: the page's λ lens on one rollout a worker posted (`Trainer.lensBatch()`), computed by
//! the core's `algo::lens` — the trainer's own GAE — never in JS.

use js_sys::{Float32Array, Float64Array, Object, Uint8Array};
use wasm_bindgen::prelude::*;

use super::{js_err, set};
use crate::algo::lens::GaeBatch;

/// `new Lens(json)` from `Trainer.lensBatch()`; throws naming what does not fit.
#[wasm_bindgen]
pub struct Lens {
    batch: GaeBatch,
}

#[wasm_bindgen]
impl Lens {
    #[wasm_bindgen(constructor)]
    pub fn new(json: &str) -> Result<Lens, JsError> {
        let batch: GaeBatch = serde_json::from_str(json).map_err(|e| JsError::new(&format!("λ lens batch: {e}")))?;
        batch.validate().map_err(js_err)?;
        Ok(Lens { batch })
    }

    /// The λ the run collected this rollout with.
    #[wasm_bindgen(getter)]
    pub fn lambda(&self) -> f32 {
        self.batch.lambda
    }

    #[wasm_bindgen(getter)]
    pub fn gamma(&self) -> f32 {
        self.batch.gamma
    }

    #[wasm_bindgen(getter)]
    pub fn envs(&self) -> u32 {
        self.batch.envs as u32
    }

    /// Steps per env in the rollout.
    #[wasm_bindgen(getter)]
    pub fn steps(&self) -> u32 {
        self.batch.steps() as u32
    }

    /// The iteration that collected the rollout.
    #[wasm_bindgen(getter)]
    pub fn iteration(&self) -> f64 {
        self.batch.iteration as f64
    }

    /// Env `env`'s stretch: `{ rewards, values, tdErrors, atRun, atLambda, monteCarlo }`
    /// (Float32Arrays over time) and `ended` (a Uint8Array, 1 where an episode ended), with the
    /// advantages at `lambda` beside the run's. Throws if `lambda` is not in [0, 1].
    pub fn stretch(&self, env: u32, lambda: f32) -> Result<Object, JsError> {
        check_lambda(lambda)?;
        let s = self.batch.stretch(env as usize, lambda);
        let o = Object::new();
        let f = |v: &[f32]| JsValue::from(Float32Array::from(v));
        set(&o, "rewards", f(&s.rewards));
        set(&o, "values", f(&s.values));
        set(&o, "tdErrors", f(&s.td_errors));
        set(&o, "atRun", f(&s.at_run));
        set(&o, "atLambda", f(&s.at_lambda));
        set(&o, "monteCarlo", f(&s.monte_carlo));
        let ended: Vec<u8> = s.ended.iter().map(|&e| e as u8).collect();
        set(&o, "ended", Uint8Array::from(&ended[..]).into());
        Ok(o)
    }

    /// Over the whole batch, at `points` λ values evenly over [0, 1]: `{ lambdas, variance,
    /// correlation }` (Float64Arrays): the advantages' variance and their correlation with the
    /// Monte-Carlo return's (λ = 1).
    pub fn sweep(&self, points: u32) -> Result<Object, JsError> {
        if !(2..=1001).contains(&points) {
            return Err(JsError::new(&format!("λ lens: points must be 2 to 1001, got {points}")));
        }
        let lambdas: Vec<f32> = (0..points).map(|i| i as f32 / (points - 1) as f32).collect();
        let sweep = self.batch.sweep(&lambdas);
        let o = Object::new();
        let col = |f: &dyn Fn(&crate::algo::lens::LensPoint) -> f64| {
            JsValue::from(Float64Array::from(&sweep.iter().map(f).collect::<Vec<f64>>()[..]))
        };
        set(&o, "lambdas", col(&|p| p.lambda as f64));
        set(&o, "variance", col(&|p| p.variance));
        set(&o, "correlation", col(&|p| p.correlation));
        Ok(o)
    }
}

fn check_lambda(lambda: f32) -> Result<(), JsError> {
    if (0.0..=1.0).contains(&lambda) {
        Ok(())
    } else {
        Err(JsError::new(&format!("λ lens: λ must be in [0, 1], got {lambda}")))
    }
}
