//! Exact checks of the port against the spec and Gymnasium's measured values.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::bipedal_walker::{FINISH_X, INIT_X, SPAWN};
use walker_lab::env::episodes::{motor_check, random_episode, zero_episode, Summary};
use walker_lab::env::lidar::{ray_directions, LIDAR_RANGE};
use walker_lab::env::physics::*;
use walker_lab::env::terrain::*;
use walker_lab::env::{BipedalWalker, EnvConfig, EnvError};

fn close(a: f32, b: f32, tol: f32, what: &str) {
    assert!((a - b).abs() <= tol, "{what}: {a} vs {b} (tol {tol})");
}

/// The port's sizes and limits against the numbers in the spec's constants table
/// (`bipedal_walker.md`, "Constants", its metre column), which Gymnasium's source derives from
/// pixels: each is computed here from the port's own constants, so a wrong derivation (a missing
/// `/ SCALE`, the wrong pad count) fails, not only a wrong literal.
#[test]
fn derived_sizes_match_the_specs_metre_values() {
    let spec = [
        ("lidar range", LIDAR_RANGE, 5.333333),
        ("hip anchor (LEG_DOWN)", LEG_DOWN, -0.266667),
        ("thigh width", LEG_W, 0.266667),
        ("shin width (0.8 LEG_W)", SHIN_W, 0.213333),
        ("leg length", LEG_H, 1.133333),
        ("terrain step", TERRAIN_STEP as f32, 0.466667),
        ("terrain height", TERRAIN_HEIGHT as f32, 3.333333),
        ("terrain span (199 steps)", (TERRAIN_LENGTH - 1) as f32 * TERRAIN_STEP as f32, 92.8667),
        ("start x", INIT_X as f32, 4.666667),
        ("start y (TERRAIN_HEIGHT + 2 LEG_H)", TERRAIN_HEIGHT as f32 + 2.0 * LEG_H, 5.6),
        ("finish line", FINISH_X as f32, 88.666667),
    ];
    for (what, ours, want) in spec {
        close(ours, want, 1e-4, what);
    }
    // One env step is one physics step of 1/FPS, under Gymnasium's gravity; the time limits.
    assert_eq!((1.0 / FPS, GRAVITY), (0.02, -10.0));
    assert_eq!((EnvConfig::default().time_limit(), EnvConfig::hardcore().time_limit()), (1600, 2000));
}

#[test]
fn masses_centres_of_mass_and_inertia_match_box2d_within_1e_4() {
    let env = BipedalWalker::new(EnvConfig::default());
    let w = env.world();
    let hull = &w.world.bodies[w.robot.hull];
    close(hull.mass(), 5.422222, 1e-4, "hull mass");
    let c = hull.local_center_of_mass();
    close(c.x, -0.020036, 1e-4, "hull com x");
    close(c.y, -0.005647, 1e-4, "hull com y");
    let inertia = |b: &rapier2d::prelude::RigidBody| 1.0 / b.mass_properties().local_mprops.inv_principal_inertia;
    close(inertia(hull), 1.999395, 1e-4, "hull inertia about com");
    for (i, (m, inert)) in
        [(0.302222, 0.034140), (0.241778, 0.026796), (0.302222, 0.034140), (0.241778, 0.026796)].iter().enumerate()
    {
        let b = &w.world.bodies[w.robot.legs[i]];
        close(b.mass(), *m, 1e-4, "leg mass");
        close(inertia(b), *inert, 1e-4, "leg inertia");
    }
}

#[test]
fn spawn_pose_is_consistent_with_the_joints() {
    // Forward kinematics places every body; the joint readings give back the spawn angles.
    let env = BipedalWalker::new(EnvConfig::default());
    for j in 0..4 {
        let (angle, _) = env.world().joint(j);
        close(angle, SPAWN.joint_angles[j], 1e-5, "spawn joint angle");
    }
}

#[test]
fn observation_formulas_and_flat_ground_lidar_at_reset() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let obs = env.reset(0);
    let w = env.world();
    let hull = &w.world.bodies[w.robot.hull];
    close(obs[0], SPAWN.hull.angle, 1e-6, "hull angle");
    close(obs[1], 0.04 * hull.angvel(), 1e-7, "0.04·ω");
    close(obs[2], 0.12 * hull.linvel().x, 1e-7, "0.12·vx");
    close(obs[3], 0.08 * hull.linvel().y, 1e-7, "0.08·vy");
    for side in 0..2 {
        let b = 4 + 5 * side;
        let (hip, hip_speed) = w.joint(2 * side);
        let (knee, knee_speed) = w.joint(2 * side + 1);
        close(obs[b], hip, 1e-7, "hip angle");
        close(obs[b + 1], hip_speed / 4.0, 1e-7, "hip speed/4");
        close(obs[b + 2], knee + 1.0, 1e-7, "knee + 1");
        close(obs[b + 3], knee_speed / 6.0, 1e-7, "knee speed/6");
        // ±0.05 reference: the thigh's world angle is hull + ref + joint angle.
        let thigh = w.world.bodies[w.robot.legs[2 * side]].rotation().angle();
        close(thigh, obs[0] + JOINT_REF[2 * side] + obs[b], 1e-5, "hip reference angle");
    }
    // The start pad is flat: fraction_i = min(1, h / (R cos(0.15 i))).
    let h = env.hull_position()[1] - TERRAIN_HEIGHT as f32;
    for (i, d) in ray_directions().iter().enumerate() {
        close(d[0], (0.15 * i as f32).sin(), 1e-6, "ray direction");
        close(obs[14 + i], (h / (LIDAR_RANGE * (0.15 * i as f32).cos())).min(1.0), 1e-5, "lidar on flat ground");
    }
    // Box2D measured 0.44985 for ray 0 after its first step (trace t = 1): the same height.
    close(obs[14], 0.44985, 2e-4, "spawn height");
}

#[test]
fn motor_check_reaches_box2d_speeds_in_one_step() {
    let (hip, knee) = motor_check(&EnvConfig::default());
    close(hip, 4.0, 0.05, "hip speed after a full hip action");
    close(knee, -6.0, 0.05, "knee speed after a full negative knee action");
}

#[test]
fn zero_action_collapses_like_box2d() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    for seed in 0..3 {
        let r = zero_episode(&mut env, seed);
        assert!(r.fell, "seed {seed}: the hull touches down");
        assert!((80..=200).contains(&r.length), "seed {seed}: touch-down at step {}", r.length);
        assert!((r.ret + 100.0).abs() <= 15.0, "seed {seed}: return {}", r.ret);
    }
}

#[test]
fn random_actions_over_30_seeds_score_like_box2d() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let reports: Vec<_> = (0..30).map(|s| random_episode(&mut env, s)).collect();
    let s = Summary::of(&reports);
    assert!((-125.0..=-85.0).contains(&s.mean), "mean return {}", s.mean);
}

#[test]
fn non_finite_actions_are_refused_and_the_episode_goes_on() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let mut twin = BipedalWalker::new(EnvConfig::default());
    env.reset(5);
    twin.reset(5);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let err = env.step(&[0.1, bad, 0.0, 0.0]).unwrap_err();
        let EnvError::NonFiniteAction { index, value } = err.clone();
        assert_eq!(index, 1);
        assert_eq!(value.to_bits(), bad.to_bits());
        assert!(err.to_string().contains("action[1]"), "{err}");
    }
    assert_eq!(env.steps(), 0);
    // Nothing changed: the refused calls leave the trajectory identical to a twin's.
    for _ in 0..20 {
        let a = env.step(&[0.3, -0.2, 0.5, 0.1]).unwrap();
        let b = twin.step(&[0.3, -0.2, 0.5, 0.1]).unwrap();
        assert_eq!(a, b);
    }
}

#[test]
fn out_of_range_actions_saturate_like_gymnasium() {
    // |a| > 1 gives the same torque cap (80 N·m) and torque cost as |a| = 1; the sign still applies.
    let mut a = BipedalWalker::new(EnvConfig::default());
    let mut b = BipedalWalker::new(EnvConfig::default());
    a.reset(2);
    b.reset(2);
    for _ in 0..30 {
        let sa = a.step(&[3.0, -7.5, 1.0, -1.0]).unwrap();
        let sb = b.step(&[1.0, -1.0, 1.0, -1.0]).unwrap();
        assert_eq!(sa, sb);
    }
}

#[test]
fn same_seed_same_actions_give_bit_identical_trajectories() {
    let run = || {
        let mut env = BipedalWalker::new(EnvConfig::hardcore());
        let mut out = vec![env.reset(11)];
        for t in 0..300 {
            let x = (t as f32 * 0.37).sin();
            let s = env.step(&[x, -x, 0.5 * x, 0.2]).unwrap();
            out.push(s.obs);
            if s.terminated || s.truncated {
                break;
            }
        }
        out
    };
    let (a, b) = (run(), run());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.map(f32::to_bits), y.map(f32::to_bits));
    }
    let mut env = BipedalWalker::new(EnvConfig::default());
    assert_ne!(env.reset(1), env.reset(2), "different seeds give different episodes");
}

#[test]
fn a_fall_gives_exactly_minus_100_and_latches() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(0);
    let mut last = None;
    for _ in 0..400 {
        let s = env.step(&[0.0; 4]).unwrap();
        if s.terminated {
            last = Some(s);
            break;
        }
    }
    let s = last.expect("zero action falls");
    assert_eq!(s.reward, -100.0);
    assert!(!s.truncated);
    let again = env.step(&[0.0; 4]).unwrap();
    assert!(again.terminated && again.reward == -100.0, "game over latches until reset");
}

#[test]
fn time_limit_truncates_without_terminating() {
    let config = EnvConfig { max_episode_steps: Some(5), ..EnvConfig::default() };
    let mut env = BipedalWalker::new(config);
    env.reset(0);
    for t in 1..=5 {
        let s = env.step(&[0.0; 4]).unwrap();
        assert_eq!(s.truncated, t == 5);
        assert!(!s.terminated);
    }
}

#[test]
fn invalid_configs_are_refused_with_a_message() {
    let mut c = EnvConfig::default();
    c.physics.substeps = 0;
    assert!(BipedalWalker::try_new(c).err().expect("refused").contains("substeps"));
    let c = EnvConfig { max_episode_steps: Some(0), ..EnvConfig::default() };
    assert!(BipedalWalker::try_new(c).is_err());
}

/// `hull_speed` reads the hull's forward speed back from the observation as the world has it,
/// and `over_speed_reward` is the shaping's `130/30 · Δx` for the part of it above the cap. A walk
/// forward and a fall backward give speeds on both sides of zero.
#[test]
fn the_observation_tells_the_hull_speed_and_the_reward_for_the_part_above_a_cap() {
    use walker_lab::env::bipedal_walker::{hull_speed, progress_reward};
    use walker_lab::env::episodes::over_speed_reward;
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(3);
    let (mut fastest, mut slowest) = (0.0f32, 0.0f32);
    for t in 0..300 {
        let a = if (t / 20) % 2 == 0 { 1.0 } else { -1.0 };
        let step = env.step(&[a, -a, -a, a]).unwrap();
        let w = env.world();
        let v = w.world.bodies[w.robot.hull].linvel().x;
        let read = hull_speed(&step.obs);
        close(read, v, 1e-5 * (1.0 + v.abs()), &format!("step {t}: hull speed"));
        (fastest, slowest) = (fastest.max(read), slowest.min(read));
        for cap in [0.0f32, 0.3] {
            let want = if read > cap { 130.0 * (read - cap) as f64 / 30.0 / 50.0 } else { 0.0 };
            let got = over_speed_reward(&step.obs, cap);
            assert!((got - want).abs() < 1e-9, "step {t}, cap {cap}: {got} against {want}");
        }
        if step.terminated || step.truncated {
            break;
        }
    }
    assert!(fastest > 0.3 && slowest < 0.0, "speeds from {slowest} to {fastest}");
    // One metre per second for a step of 1/50 s, at 130/30 per metre.
    assert!((progress_reward(1.0) - 130.0 / 30.0 / 50.0).abs() < 1e-12);
}
