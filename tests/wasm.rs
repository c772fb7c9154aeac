//! The wasm build, run under Node by `wasm-pack test --node -- --test wasm`: the JS-facing API,
//! refusal of a NaN action, the re-tuned heuristic walking, a trajectory checksum equal to the
//! native one (with the SIMD128 product installed, which must also match a naive loop), and
//! `newSeed()` on Node's `crypto`.
//!
//! Every wasm test lives in this one file: `scripts/test.sh` builds only this target for wasm32,
//! since each test binary links the whole crate with LTO (about 90 s apiece on a 2-core host, of
//! the 14 minutes the wasm build took when every target was built).
#![cfg(target_arch = "wasm32")]
#![allow(clippy::ok_expect)] // JsError is not Debug, so `expect` on the Result itself is unavailable

use walker_lab::env::episodes::{heuristic_episode, trajectory_checksum};
use walker_lab::env::{BipedalWalker, EnvConfig, HeuristicParams};
use wasm_bindgen_test::*;

include!("common/golden.rs");
include!("common/gemm_oracle.rs");

/// The SIMD128 product the wasm edge installs (`walker_lab::wasm::kernels`) sums exactly as the
/// naive loop does, on every shape class, in both layouts of `a`.
#[wasm_bindgen_test]
fn the_simd128_product_is_installed_and_sums_as_the_naive_loop_does() {
    walker_lab::wasm::kernels::install();
    let installed = walker_lab::nn::kernels::kernels().gemm;
    let simd: walker_lab::nn::kernels::GemmKernel = walker_lab::wasm::kernels::gemm;
    assert!(std::ptr::fn_addr_eq(installed, simd), "the SIMD128 product is not the installed one");
    check_gemm_against_naive_loop();
    check_transpose_against_definition();
}

#[wasm_bindgen_test]
fn the_js_env_hands_over_exactly_the_core_envs_observations_and_rewards() {
    let mut core = BipedalWalker::new(EnvConfig::default());
    let mut js = walker_lab::wasm::WalkerEnv::new(false);
    let obs = js.reset(0.0).ok().expect("reset").to_vec();
    assert_eq!(obs, core.reset(0).to_vec());
    let action = [0.5, -0.5, 0.5, -0.5];
    let s = core.step(&action).unwrap();
    assert!(!s.terminated && !s.truncated);
    let out = js.step(&action).ok().expect("step");
    let get = |k: &str| js_sys::Reflect::get(&out, &k.into()).expect("a field");
    assert_eq!(js_sys::Float32Array::from(get("obs")).to_vec(), s.obs.to_vec());
    assert_eq!(get("reward").as_f64(), Some(s.reward));
    assert_eq!(get("terminated").as_bool(), Some(false));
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

#[wasm_bindgen_test]
fn js_trainer_trains_in_slices_changes_knobs_and_exports_a_policy_the_viewer_plays() {
    use walker_lab::wasm::{JsTrainer, Viewer};
    let mut t = JsTrainer::new("ppo", "tuned", r#"{"rollout_steps": 16}"#, false, 1.0).ok().expect("valid config");
    let mut episodes = 0;
    for _ in 0..4 {
        episodes += t.train(256).ok().expect("trains");
    }
    assert!(t.global_step() >= 1024.0 && t.iteration() >= 3.0);
    assert!(episodes > 0, "some episodes end within 1024 steps of 16 envs");
    assert!(t.set_config(r#"{"lambda": 0.8, "actor_lr": 1e-4}"#).is_ok());
    assert!(t.config_json().contains("\"lambda\":0.8"));
    assert!(t.set_config(r#"{"lambda": 1.5}"#).is_err(), "λ out of range is refused");
    assert!(t.set_config(r#"{"actor": {"hidden": [8]}}"#).is_err(), "the network cannot change mid-run");
    assert!(t.config_json().contains("\"lambda\":0.8"), "a refused change leaves the run as it was");
    assert!(t.train(256).is_ok());
    let policy = t.export_policy().ok().expect("exports");
    let mut v = Viewer::new(false, 0.0).ok().expect("viewer");
    assert_eq!(v.load_policy(&policy).ok().expect("loads"), "ppo");
    assert!(v.load_policy("{}").is_err());
    for _ in 0..20 {
        v.step(&[]).ok().expect("steps");
    }
    assert_eq!(v.steps(), 20);
    assert!(v.step(&[1.0, -1.0, 0.5, 0.0]).is_ok(), "keyboard actions");
    assert!(v.step(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
    assert!(v.step(&[0.0; 3]).is_err());
}

#[wasm_bindgen_test]
fn js_config_surface_validates_and_describes_the_knobs() {
    use walker_lab::wasm::{check_config, form_fields, knobs, validate_config, JsTrainer};
    assert!(validate_config("a2c", "paper", "").ok().expect("preset").contains("\"lambda\":0.99"));
    let ok: serde_json::Value = serde_json::from_str(&check_config("ppo", "tuned", r#"{"lambda": 0.8}"#)).unwrap();
    assert_eq!(ok["ok"].as_bool(), Some(true));
    assert!((ok["config"]["lambda"].as_f64().unwrap() - 0.8).abs() < 1e-6, "{ok}");
    // The field at fault is found by name: "actor_lr must be …" is about actor_lr, not lambda.
    let bad: serde_json::Value =
        serde_json::from_str(&check_config("ppo", "tuned", r#"{"lambda": 0.8, "actor_lr": 2}"#)).unwrap();
    assert_eq!((bad["ok"].as_bool(), bad["field"].as_str()), (Some(false), Some("actor_lr")), "{bad}");
    assert!(bad["error"].as_str().unwrap().contains("actor_lr must be in (0, 1], got 2"), "{bad}");
    let unknown: serde_json::Value = serde_json::from_str(&check_config("sarsa", "tuned", "")).unwrap();
    assert_eq!((unknown["ok"].as_bool(), unknown["field"].as_str()), (Some(false), None));
    let q: serde_json::Value = serde_json::from_str(&form_fields("q-learning").ok().expect("fields")).unwrap();
    assert_eq!(q, serde_json::json!({ "lambda": null, "lr": "alpha", "gamma": "gamma" }));
    assert!(validate_config("ppo", "paper", r#"{"gamma": 0}"#).is_err());
    assert!(validate_config("ppo", "paper", "not json").is_err());
    assert!(validate_config("sarsa", "paper", "").is_err());
    let k = knobs("ppo").ok().expect("knobs");
    assert!(k.contains("\"name\":\"lambda\"") && k.contains("\"max\":1.0"), "{k}");
    assert!(JsTrainer::new("ppo", "tuned", r#"{"minibatch_size": 0}"#, false, 1.0).is_err());
    assert!(JsTrainer::new("q-learning", "paper", "", false, -1.0).is_err(), "negative seed");
}

/// An absurd learning rate makes PPO diverge within a few iterations: `train` refuses with the
/// iteration and the quantity, `diverged` says the same, and training stays stopped.
#[wasm_bindgen_test]
fn a_run_that_diverges_says_so_and_stops() {
    use walker_lab::wasm::JsTrainer;
    // 10 epochs: with the preset's 4, lr 1 took more than 40 iterations.
    let overrides = r#"{"actor_lr": 1, "critic_lr": 1, "num_envs": 4, "rollout_steps": 1024, "epochs": 10}"#;
    let mut t = JsTrainer::new("ppo", "tuned", overrides, false, 1.0).ok().expect("a valid config");
    let mut error = None;
    for _ in 0..40 {
        if let Err(e) = t.train(4096) {
            error = Some(e);
            break;
        }
    }
    assert!(error.is_some(), "lr 1 diverges within 40 iterations");
    let why = t.diverged().expect("the trainer says why");
    assert!(why.starts_with("diverged at iteration ") && why.contains("is not finite"), "{why}");
    assert!(t.train(1).is_err(), "a diverged run trains no more");
}

/// A run checkpointed in wasm mid-rollout and resumed from the file ends in the same state, bit
/// for bit, as the run never stopped; the page's record rides along; damaged files are refused.
#[wasm_bindgen_test]
fn a_js_trainer_resumes_from_its_checkpoint_to_the_same_bits() {
    use walker_lab::wasm::JsTrainer;
    let overrides = r#"{"rollout_steps": 16}"#;
    let mut straight = JsTrainer::new("ppo", "tuned", overrides, false, 1.0).ok().expect("valid");
    let mut first = JsTrainer::new("ppo", "tuned", overrides, false, 1.0).ok().expect("valid");
    straight.train(700).ok().unwrap();
    first.train(700).ok().unwrap();
    // 704 steps: 2.75 rollouts of 16 envs × 16 steps, so the file holds a part-filled rollout.
    assert_eq!(first.global_step(), 704.0);
    let file = first.checkpoint(r#"{"preset": "tuned", "curve": [1, 2]}"#).ok().expect("checkpoints");
    let mut resumed = JsTrainer::from_checkpoint(&file).ok().expect("resumes");
    assert_eq!(resumed.checkpoint_run().as_deref(), Some(r#"{"curve":[1,2],"preset":"tuned"}"#));
    straight.train(800).ok().unwrap();
    resumed.train(800).ok().unwrap();
    assert_eq!(resumed.checkpoint("").ok().unwrap(), straight.checkpoint("").ok().unwrap());
    assert_eq!(resumed.export_policy().ok().unwrap(), straight.export_policy().ok().unwrap());
    assert!(JsTrainer::from_checkpoint(&file[..file.len() / 2]).is_err(), "a truncated file is refused");
    assert!(JsTrainer::from_checkpoint(&file.replacen("\"seed\":1", "\"seed\":3", 1)).is_err(), "a changed one too");
    assert!(first.checkpoint("{not json").is_err(), "the page's record must be JSON");
}

/// `newSeed()` (Node's global `crypto`, getrandom's `wasm_js` backend): whole numbers the page's
/// seed check accepts, and fresh ones each call.
#[wasm_bindgen_test]
fn new_seed_gives_whole_numbers_up_to_2_pow_53_minus_1_and_fresh_ones() {
    let seeds: Vec<f64> =
        (0..20).map(|_| walker_lab::wasm::new_seed().ok().expect("crypto is available in Node")).collect();
    for &s in &seeds {
        assert!(s.is_finite() && s >= 0.0 && s.fract() == 0.0, "{s} is not a whole number ≥ 0");
        assert!(s <= 9_007_199_254_740_991.0, "{s} is above 2⁵³ − 1");
        // The trainer's seed check takes it back: the page can start a run on it.
        assert!(walker_lab::wasm::WalkerEnv::new(false).reset(s).is_ok(), "reset({s}) refused");
    }
    assert!(seeds.iter().any(|&s| s != seeds[0]), "20 draws all equal: {seeds:?}");
}
