//! Short-horizon dynamics against Box2D: Gymnasium's recorded heuristic trace replayed
//! open-loop from the fixture's start (its terrain and push through the recorded draws).
//!
//! The tolerance — joint angles within 0.1 rad, hull angle within 0.02 rad — is justified in
//! `docs/PHYSICS.md`: Box2D's single 20 ms step moves positions with the end-of-step velocity,
//! and a one-step difference in a foot's touch-down changes a free shin's speed by several rad/s
//! while its angle moves by hundredths; so velocities are reported but not gated. The pinned
//! step counts are the best reached; they may only go up.
#![cfg(not(target_arch = "wasm32"))]
mod common;

use walker_lab::env::bipedal_walker::{Action, Observation};
use walker_lab::env::episodes::{replay_fixture, steps_within};
use walker_lab::env::EnvConfig;

fn trace(entry: &serde_json::Value) -> Vec<(Action, Observation)> {
    entry["heuristic_trace_first_200"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let a: Vec<f32> = common::floats(&s["action"]).iter().map(|&v| v as f32).collect();
            let o: Vec<f32> = common::floats(&s["obs"]).iter().map(|&v| v as f32).collect();
            (a.try_into().unwrap(), o.try_into().unwrap())
        })
        .collect()
}

/// Best agreement reached with the default physics (normal seed 0, hardcore seed 3).
const PINNED_STEPS: [usize; 2] = [28, 26];

#[test]
fn replay_of_box2d_trace_agrees_for_the_pinned_number_of_steps() {
    for (i, entry) in common::fixtures().iter().enumerate() {
        let config = if i == 0 { EnvConfig::default() } else { EnvConfig::hardcore() };
        let replay = replay_fixture(&config, &common::draws(entry), &trace(entry));
        // Our reset is Box2D's state after its first step: it must match closely.
        assert!(replay[0].joint_angle < 1e-3 && replay[0].hull_angle < 1e-4, "{:?}", replay[0]);
        let within = steps_within(&replay, 0.1, 0.02, f32::INFINITY);
        assert!(
            within >= PINNED_STEPS[i],
            "{}: {within} steps within tolerance, pinned {}",
            entry["env_id"],
            PINNED_STEPS[i]
        );
    }
}

/// The first 200 steps of a tuned-A2C gait that falls in Box2D (docs/solve/both seed 227's best
/// policy on development seed 1003), recorded state by state in Gymnasium 1.4.0 by
/// `bash scripts/gymnasium.sh scripts/gymnasium_states.py --policy
/// docs/solve/both/a2c-tuned-both-227/best-policy.json --first-seed 1003 --max-steps 200
/// --digits 7 --out tests/fixtures/box2d_states.json`.
const BOX2D_STATES: &str = include_str!("fixtures/box2d_states.json");

/// Our mean one-step error in the hull's angular velocity on those states (rad/s), as measured
/// with the default physics and with Box2D's angular slop on the joint limits. They may only go
/// down (docs/PHYSICS.md, *The one-step replay*).
const PINNED_HULL_W_ERROR: [f32; 2] = [0.74, 0.161];

#[test]
fn one_step_error_on_box2d_states_stays_within_the_pinned_bound() {
    use walker_lab::env::physics::BOX2D_ANGULAR_SLOP;
    use walker_lab::env::state_replay::{replay_episode, ErrorSummary, Recording};
    use walker_lab::env::PhysicsSettings;
    let rec = Recording::parse(BOX2D_STATES).unwrap();
    let ep = &rec.episodes[0];
    assert_eq!(ep.steps.len(), 200);
    let slop = PhysicsSettings { limit_slop: BOX2D_ANGULAR_SLOP, ..PhysicsSettings::default() };
    let errors: Vec<f32> = [PhysicsSettings::default(), slop]
        .iter()
        .map(|p| ErrorSummary::of(&replay_episode(p, ep)).unwrap().hull_velocity_mean[2])
        .collect();
    for (e, pinned) in errors.iter().zip(PINNED_HULL_W_ERROR) {
        assert!(*e <= pinned, "hull ω error {e} rad/s, pinned {pinned}: {errors:?}");
    }
    // The finding the pins record: Box2D's resting knees sit in the slop past their limits, and
    // a port without it pushes them back (at least 3× the error).
    assert!(errors[0] > 3.0 * errors[1], "{errors:?}");
}
