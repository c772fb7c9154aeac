//! The wasm build, run under Node by `wasm-pack test --node`: the JS-facing API, refusal of a
//! NaN action, the re-tuned heuristic walking, and a trajectory checksum equal to the native one.
#![cfg(target_arch = "wasm32")]

use walker_lab::env::episodes::{heuristic_episode, trajectory_checksum};
use walker_lab::env::{BipedalWalker, EnvConfig, HeuristicParams};
use wasm_bindgen_test::*;

include!("common/golden.rs");

#[wasm_bindgen_test]
fn reset_and_step() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let obs = env.reset(0);
    assert_eq!(obs.len(), 24);
    let s = env.step(&[0.5, -0.5, 0.5, -0.5]).unwrap();
    assert!(!s.terminated && !s.truncated);
    assert!(s.reward.is_finite());
}

#[wasm_bindgen_test]
fn js_walker_env_resets_steps_and_refuses_bad_actions() {
    let mut env = walker_lab::wasm::WalkerEnv::new(false);
    assert_eq!(env.reset(0.0).ok().expect("reset").length(), 24);
    assert!(env.step(&[0.1, 0.2, 0.3, 0.4]).is_ok());
    assert!(env.step(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
    assert!(env.step(&[0.0; 3]).is_err());
    assert!(env.reset(-1.0).is_err());
    assert!(env.reset(0.5).is_err());
    assert_eq!(env.steps(), 1);
    let hex = walker_lab::wasm::trajectory_checksum(false, 3.0, 3000).ok().expect("checksum");
    assert_eq!(hex, format!("{GOLDEN_CHECKSUM_NORMAL:016x}"));
}

#[wasm_bindgen_test]
fn nan_action_is_refused_and_env_stays_usable() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(0);
    assert!(env.step(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
    assert_eq!(env.steps(), 0);
    assert!(env.step(&[0.0; 4]).is_ok());
}

#[wasm_bindgen_test]
fn tuned_heuristic_walks_on_a_fixed_seed() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let r = heuristic_episode(&mut env, &HeuristicParams::tuned(), WALK_SEED);
    assert!(r.finished, "{r:?}");
}

#[wasm_bindgen_test]
fn trajectory_checksum_equals_the_native_golden_value() {
    assert_eq!(trajectory_checksum(&EnvConfig::default(), 3, 3000), GOLDEN_CHECKSUM_NORMAL);
    assert_eq!(trajectory_checksum(&EnvConfig::hardcore(), 3, 1000), GOLDEN_CHECKSUM_HARDCORE);
}

#[wasm_bindgen_test]
fn training_checksums_equal_the_native_golden_values() {
    use walker_lab::algo::{checksum_runs, training_checksum};
    for ((name, config, steps), want) in checksum_runs().into_iter().zip(GOLDEN_TRAINING) {
        assert_eq!(training_checksum(&config, 1, steps).unwrap(), want, "{name}");
    }
}
