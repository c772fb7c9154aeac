//! Domain randomisation (`PhysicsSettings::randomize`): off, nothing changes — not the bits of a
//! trajectory, nor the JSON of a config; on, each episode's friction, motor strength and
//! densities are drawn from their ranges by the episode's seed alone, and they act.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::{motor_check, trajectory_checksum};
use walker_lab::env::{BipedalWalker, EnvConfig, Perturbation, PhysicsSettings, Randomization};

fn with(randomize: Randomization) -> EnvConfig {
    EnvConfig {
        physics: PhysicsSettings { randomize: Some(randomize), ..PhysicsSettings::default() },
        ..EnvConfig::default()
    }
}

#[test]
fn ranges_of_one_leave_every_bit_as_the_nominal_physics_and_off_leaves_the_json_alone() {
    let ones = with(Randomization { friction: [1.0, 1.0], torque: [1.0, 1.0], density: [1.0, 1.0] });
    assert_eq!(trajectory_checksum(&ones, 3, 600), trajectory_checksum(&EnvConfig::default(), 3, 600));
    let json = serde_json::to_string(&PhysicsSettings::default()).unwrap();
    assert!(!json.contains("randomize") && !json.contains("box2d_contact_flags"), "{json}");
}

#[test]
fn each_seed_draws_its_own_physics_within_the_ranges_and_the_same_seed_the_same() {
    let r = Randomization { friction: [0.7, 1.3], torque: [0.8, 1.2], density: [0.9, 1.1] };
    let mut env = BipedalWalker::new(with(r.clone()));
    let mut draws = Vec::new();
    for seed in 0..20 {
        env.reset(seed);
        let p = env.perturbation();
        for (v, [lo, hi]) in [(p.friction, r.friction), (p.torque, r.torque), (p.density, r.density)] {
            assert!((lo..=hi).contains(&v), "seed {seed}: {p:?}");
        }
        draws.push(p);
    }
    env.reset(7);
    assert_eq!(env.perturbation(), draws[7], "the same seed draws the same physics");
    assert!(draws.windows(2).all(|w| w[0] != w[1]), "every episode draws anew");
    assert_ne!(draws[0], Perturbation::NOMINAL);
    // The terrain stream is untouched: the same seed gives the same ground with or without.
    let mut plain = BipedalWalker::new(EnvConfig::default());
    plain.reset(5);
    env.reset(5);
    assert_eq!(plain.terrain().y, env.terrain().y);
}

#[test]
fn a_weaker_motor_turns_the_hip_slower_and_bad_ranges_are_refused_by_name() {
    let (hip, _) = motor_check(&EnvConfig::default());
    let weak = with(Randomization { friction: [1.0, 1.0], torque: [0.5, 0.5], density: [1.0, 1.0] });
    let (weak_hip, _) = motor_check(&weak);
    assert!(weak_hip < hip - 0.2, "hip speed {weak_hip} with half the torque, {hip} with all of it");
    for (r, needle) in [
        (Randomization { friction: [0.4, 1.0], torque: [1.0, 1.0], density: [1.0, 1.0] }, "physics.randomize.friction"),
        (Randomization { friction: [1.0, 1.0], torque: [1.2, 0.9], density: [1.0, 1.0] }, "low end 1.2 is above"),
    ] {
        let e = with(r).validate().unwrap_err();
        assert!(e.contains(needle), "{e}");
    }
}
