//! Gymnasium's contact-flag semantics, replayed on the polyline (`PhysicsSettings::
//! box2d_contact_flags`): with PPO seed 1's walker driving (tests/fixtures/ppo-tuned-seed1-policy.json,
//! whose feet cross segment junctions while down), the flag never claims a contact the shin does
//! not have, and it reads 0 on part of the steps the shin stands on the ground, as Box2D's
//! per-segment Begin/End events leave it; without the option it is the touching state.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::env::{BipedalWalker, EnvConfig, PhysicsSettings};

fn shares(box2d_contact_flags: bool) -> (u32, u32, u32) {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/ppo-tuned-seed1-policy.json"))
            .unwrap();
    let policy = PolicyFile::from_json(&text).unwrap().policy().unwrap();
    let physics = PhysicsSettings { box2d_contact_flags, ..PhysicsSettings::default() };
    let mut env = BipedalWalker::new(EnvConfig { physics, ..EnvConfig::default() });
    let mut obs = env.reset(0);
    let (mut steps, mut touching, mut dropped) = (0, 0, 0);
    loop {
        let s = env.step(&policy.act(&obs)).unwrap();
        let shin = env.world().robot.leg_colliders[1];
        let (touch, flag) = (env.world().touching(shin), env.leg_contact()[0]);
        assert!(touch || !flag, "step {steps}: the flag claims a contact the shin does not have");
        assert_eq!(flag as u8 as f32, s.obs[8], "the observation carries the flag");
        steps += 1;
        touching += touch as u32;
        dropped += (touch && !flag) as u32;
        obs = s.obs;
        if s.terminated || s.truncated {
            return (steps, touching, dropped);
        }
    }
}

#[test]
fn box2d_flags_drop_while_a_foot_crosses_segments_and_plain_flags_do_not() {
    let (steps, touching, dropped) = shares(true);
    assert!(touching > steps / 5, "leg 1 touches on {touching} of {steps} steps");
    assert!(dropped > touching / 10, "the Box2D flag reads 0 on only {dropped} of {touching} touching steps");
    assert_eq!(shares(false).2, 0, "the plain flag is the touching state");
}
