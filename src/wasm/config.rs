//! What the page's form needs, from the same tables and rules as the CLI: the knobs with their
//! ranges and presets, config validation naming the field at fault, which knob each form field
//! sets, the study's λ values, the "solved" rule, the episodes CSV schema and GAE's weights.

use js_sys::{Float32Array, Float64Array};
use serde_json::json;
use wasm_bindgen::prelude::*;

use super::{js_err, parse_json};
use crate::algo::config::error_field;
use crate::algo::rollout::gae_weights as weights;
use crate::algo::{Algo, AlgoConfig, EpisodeRecord, Preset, SOLVED_EPISODES, SOLVED_RETURN, STUDY_LAMBDAS};

/// The numeric knobs of an algorithm: name, range, description and both presets' values (JSON).
#[wasm_bindgen]
pub fn knobs(algo: &str) -> Result<String, JsError> {
    Ok(AlgoConfig::knobs_json(Algo::parse(algo).map_err(js_err)?).to_string())
}

/// Validates overrides on a preset; returns the merged config JSON or throws naming the field.
#[wasm_bindgen(js_name = validateConfig)]
pub fn validate_config(algo: &str, preset: &str, overrides: &str) -> Result<String, JsError> {
    let (algo, preset) = (Algo::parse(algo).map_err(js_err)?, Preset::parse(preset).map_err(js_err)?);
    let c = AlgoConfig::from_preset(algo, preset, &parse_json(overrides, "config")?).map_err(js_err)?;
    Ok(c.to_json().to_string())
}

/// As `validateConfig`, but never throws: `{"ok": true, "config": {…}}`, or `{"ok": false,
/// "error": message, "field": the override key the error is about, or null}`.
#[wasm_bindgen(js_name = checkConfig)]
pub fn check_config(algo: &str, preset: &str, overrides: &str) -> String {
    let result = (|| {
        let algo = Algo::parse(algo)?;
        let preset = Preset::parse(preset)?;
        let overrides: serde_json::Value = if overrides.trim().is_empty() {
            json!({})
        } else {
            serde_json::from_str(overrides).map_err(|e| format!("config: not JSON: {e}"))?
        };
        let keys: Vec<String> = overrides.as_object().map(|o| o.keys().cloned().collect()).unwrap_or_default();
        AlgoConfig::from_preset(algo, preset, &overrides).map_err(|e| {
            let field = error_field(&e, keys.iter().map(String::as_str)).map(str::to_string);
            json!({ "ok": false, "error": e, "field": field }).to_string()
        })
    })();
    match result {
        Ok(config) => json!({ "ok": true, "config": config.to_json() }).to_string(),
        Err(e) if e.starts_with('{') => e,
        Err(e) => json!({ "ok": false, "error": e, "field": null }).to_string(),
    }
}

/// Which config knob each of the page's fields sets for `algo` (null where it has none):
/// `{"lambda": …, "lr": …, "gamma": "gamma"}` — the CLI's `--lambda`, `--lr`, `--gamma`.
#[wasm_bindgen(js_name = formFields)]
pub fn form_fields(algo: &str) -> Result<String, JsError> {
    let algo = Algo::parse(algo).map_err(js_err)?;
    Ok(json!({ "lambda": algo.lambda_knob(), "lr": algo.learning_rate_knob(), "gamma": "gamma" }).to_string())
}

/// The study's λ values, for the page's λ sweep.
#[wasm_bindgen(js_name = studyLambdas)]
pub fn study_lambdas() -> Float64Array {
    Float64Array::from(&STUDY_LAMBDAS[..])
}

/// The return that counts as solved (a mean over `solvedEpisodes()` episodes).
#[wasm_bindgen(js_name = solvedThreshold)]
pub fn solved_threshold() -> f64 {
    SOLVED_RETURN
}

/// The first of the seeds periodic evaluations use (the CLI's `--eval-every` and the page's).
#[wasm_bindgen(js_name = selectionSeeds)]
pub fn selection_seeds() -> f64 {
    crate::algo::solved::SELECTION_SEEDS as f64
}

#[wasm_bindgen(js_name = solvedEpisodes)]
pub fn solved_episodes() -> u32 {
    SOLVED_EPISODES as u32
}

/// The header of an episodes CSV (no newline); `Trainer.episodesCsv()` gives the rows.
#[wasm_bindgen(js_name = episodesCsvHeader)]
pub fn episodes_csv_header() -> String {
    EpisodeRecord::CSV_HEADER.to_string()
}

/// GAE's weights (γλ)^l on the TD errors l steps ahead, l = 0..n (what λ means, for the page).
#[wasm_bindgen(js_name = gaeWeights)]
pub fn gae_weights(gamma: f64, lambda: f64, n: u32) -> Float32Array {
    Float32Array::from(&weights(gamma, lambda, n as usize)[..])
}
