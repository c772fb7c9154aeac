//! `newSeed()` in the wasm build, run under Node by `wasm-pack test --node` (Node's global
//! `crypto`, getrandom's `wasm_js` backend): whole numbers the page's seed check accepts, and
//! fresh ones each call.
#![cfg(target_arch = "wasm32")]
#![allow(clippy::ok_expect)] // JsError is not Debug, so `expect` on the Result itself is unavailable

use wasm_bindgen_test::*;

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
