//! Exports for the tests and the benchmarks, not the page: the golden checksums computed in
//! wasm (`tests/wasm.rs`, `tests/node/smoke.mjs`) and the env-throughput loop that
//! `scripts/bench_wasm.mjs` times.

use wasm_bindgen::prelude::*;

use super::{env_config, js_err, seed};
use crate::algo::{checksum_runs, training_checksum as checksum};
use crate::env::episodes;
use crate::env::BipedalWalker;

/// The trajectory fingerprint of [`episodes::trajectory_checksum`], as a hex string (u64 does
/// not fit a JS number).
#[wasm_bindgen(js_name = trajectoryChecksum)]
pub fn trajectory_checksum(hardcore: bool, seed_value: f64, steps: u32) -> Result<String, JsError> {
    Ok(format!("{:016x}", episodes::trajectory_checksum(&env_config(hardcore), seed(seed_value)?, steps)))
}

/// Runs `steps` env steps with uniform random actions (resets included) inside wasm, for the
/// throughput benchmark (`scripts/bench_wasm.mjs` times the call). Returns the episodes begun.
#[wasm_bindgen(js_name = benchRandomSteps)]
pub fn bench_random_steps(hardcore: bool, steps: u32) -> u32 {
    let mut env = BipedalWalker::new(env_config(hardcore));
    episodes::random_steps(&mut env, steps, 12345)
}

/// `algo::training_checksum` of the pinned run `index` (see `algo::checksum_runs`), as hex.
#[wasm_bindgen(js_name = trainingChecksum)]
pub fn training_checksum(index: usize) -> Result<String, JsError> {
    let runs = checksum_runs();
    let (_, config, steps) =
        runs.get(index).ok_or_else(|| JsError::new(&format!("no checksum run {index}: there are {}", runs.len())))?;
    Ok(format!("{:016x}", checksum(config, 1, *steps).map_err(js_err)?))
}
