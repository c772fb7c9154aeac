//! The environment is walkable without learning: the re-tuned heuristic reaches the finish
//! on held-out seeds, and the figures pinned here (from `walker-lab heuristic --tuned`,
//! seeds 0..100, which the tuning never saw) can only get better.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::{heuristic_episode, Summary};
use walker_lab::env::{BipedalWalker, EnvConfig, HeuristicParams};

include!("common/golden.rs");

fn summary(params: &HeuristicParams, seeds: std::ops::Range<u64>) -> Summary {
    let mut env = BipedalWalker::new(EnvConfig::default());
    Summary::of(&seeds.map(|s| heuristic_episode(&mut env, params, s)).collect::<Vec<_>>())
}

/// Pinned held-out figures of the tuned heuristic (shares of 100 episodes).
const TUNED_MIN_FINISHED: f64 = 0.95;
const TUNED_MIN_300: f64 = 0.95;

#[test]
fn tuned_heuristic_walks_to_the_finish_on_held_out_seeds() {
    let s = summary(&HeuristicParams::tuned(), 0..100);
    assert!(s.share_finished >= TUNED_MIN_FINISHED, "{s:?}");
    assert!(s.share_300 >= TUNED_MIN_300, "{s:?}");
    let mut env = BipedalWalker::new(EnvConfig::default());
    assert!(heuristic_episode(&mut env, &HeuristicParams::tuned(), WALK_SEED).finished);
}

#[test]
fn published_heuristic_runs_and_moves_forward() {
    // Gymnasium's constants are tuned to Box2D's coarse step; here they walk a few metres and
    // fall (docs/PHYSICS.md), which this test records without pretending otherwise.
    let s = summary(&HeuristicParams::published(), 0..10);
    assert!(s.mean_final_x > 6.0, "{s:?}");
}

#[test]
fn heuristic_params_round_trip_through_a_vector() {
    let p = HeuristicParams::tuned();
    assert_eq!(HeuristicParams::from_slice(&p.to_vec()), p);
    assert_eq!(p.to_vec().len(), HeuristicParams::COUNT);
}
