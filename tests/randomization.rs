//! Domain randomisation (`PhysicsSettings::randomize`): off, nothing changes — not the bits of a
//! trajectory, nor the JSON of a config; on, each episode's friction, motor strength and
//! densities are drawn from their ranges by the episode's seed alone, and they act.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::{motor_check, trajectory_checksum};
use walker_lab::env::{BipedalWalker, EnvConfig, HullKicks, Perturbation, PhysicsSettings, Randomization};

fn with(randomize: Randomization) -> EnvConfig {
    EnvConfig {
        physics: PhysicsSettings { randomize: Some(randomize), ..PhysicsSettings::default() },
        ..EnvConfig::default()
    }
}

#[test]
fn ranges_of_one_leave_every_bit_as_the_nominal_physics_and_off_leaves_the_json_alone() {
    let ones =
        with(Randomization { friction: [1.0, 1.0], torque: [1.0, 1.0], density: [1.0, 1.0], ..Randomization::NOMINAL });
    assert_eq!(trajectory_checksum(&ones, 3, 600), trajectory_checksum(&EnvConfig::default(), 3, 600));
    let json = serde_json::to_string(&PhysicsSettings::default()).unwrap();
    assert!(!json.contains("randomize") && !json.contains("box2d_contact_flags"), "{json}");
    // Training across solvers reads as it did before the geometry ranges existed (the report
    // finds its stored runs by this text).
    let solvers = serde_json::to_string(&Randomization::across_solvers()).unwrap();
    assert_eq!(solvers, r#"{"friction":[1.0,1.0],"torque":[1.0,1.0],"density":[1.0,1.0],"solvers":[[4,12],[1,32]]}"#);
}

#[test]
fn each_seed_draws_its_own_physics_within_the_ranges_and_the_same_seed_the_same() {
    let r = Randomization { friction: [0.7, 1.3], torque: [0.8, 1.2], density: [0.9, 1.1], ..Randomization::NOMINAL };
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
    let weak =
        with(Randomization { friction: [1.0, 1.0], torque: [0.5, 0.5], density: [1.0, 1.0], ..Randomization::NOMINAL });
    let (weak_hip, _) = motor_check(&weak);
    assert!(weak_hip < hip - 0.2, "hip speed {weak_hip} with half the torque, {hip} with all of it");
    for (r, needle) in [
        (
            Randomization { friction: [0.4, 1.0], torque: [1.0, 1.0], density: [1.0, 1.0], ..Randomization::NOMINAL },
            "physics.randomize.friction",
        ),
        (
            Randomization { friction: [1.0, 1.0], torque: [1.2, 0.9], density: [1.0, 1.0], ..Randomization::NOMINAL },
            "low end 1.2 is above",
        ),
    ] {
        let e = with(r).validate().unwrap_err();
        assert!(e.contains(needle), "{e}");
    }
}

#[test]
fn a_solver_list_draws_one_solver_per_episode_and_a_single_step_changes_the_trajectory() {
    let r = Randomization { solvers: vec![[4, 12], [1, 32]], ..serde_json::from_str("{}").unwrap() };
    let mut env = BipedalWalker::new(with(r.clone()));
    let solvers: Vec<_> = (0..40)
        .map(|seed| {
            env.reset(seed);
            env.perturbation().solver.expect("a solver per episode")
        })
        .collect();
    assert!(solvers.contains(&[4, 12]) && solvers.contains(&[1, 32]), "{solvers:?}");
    // The factors' draws come first, so adding solvers leaves them as they were.
    let factors =
        Randomization { friction: [0.7, 1.3], torque: [0.8, 1.2], density: [0.9, 1.1], ..Randomization::NOMINAL };
    let mut a = BipedalWalker::new(with(factors.clone()));
    let mut b = BipedalWalker::new(with(Randomization { solvers: vec![[1, 32]], ..factors }));
    a.reset(3);
    b.reset(3);
    let (pa, pb) = (a.perturbation(), b.perturbation());
    assert_eq!((pa.friction, pa.torque, pa.density), (pb.friction, pb.torque, pb.density));
    // Always the default solver: the nominal bits; always one coarse step: other bits, and
    // the same bits as setting that solver directly.
    let default_only = with(Randomization { solvers: vec![[4, 12]], ..r.clone() });
    assert_eq!(trajectory_checksum(&default_only, 3, 400), trajectory_checksum(&EnvConfig::default(), 3, 400));
    let coarse = with(Randomization { solvers: vec![[1, 32]], ..r });
    let direct = EnvConfig {
        physics: PhysicsSettings { substeps: 1, pgs_iterations: 32, ..PhysicsSettings::default() },
        ..EnvConfig::default()
    };
    assert_eq!(trajectory_checksum(&coarse, 3, 400), trajectory_checksum(&direct, 3, 400));
    assert_ne!(trajectory_checksum(&coarse, 3, 400), trajectory_checksum(&EnvConfig::default(), 3, 400));
}

#[test]
fn a_solver_out_of_range_is_refused_with_its_place_in_the_list() {
    let r = Randomization { solvers: vec![[4, 12], [0, 32]], ..serde_json::from_str("{}").unwrap() };
    let e = with(r).validate().unwrap_err();
    assert!(e.contains("physics.randomize.solvers[1].substeps"), "{e}");
    let e = serde_json::from_str::<Randomization>(r#"{"solvers":[[4]]}"#).unwrap_err().to_string();
    assert!(e.contains("length 2") || e.contains("2 elements") || e.contains("array"), "{e}");
}

/// The lowest shin end's height just after reset: the foot's clearance at spawn.
fn lowest_foot(env: &BipedalWalker) -> f32 {
    let w = env.world();
    [1, 3]
        .iter()
        .map(|&k| {
            let pose = w.body_pose(w.robot.legs[k]);
            let [_, half_h] = w.leg_half_extents(k);
            pose.y - half_h * pose.angle.cos()
        })
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn longer_and_wider_legs_are_built_as_drawn_with_the_feet_starting_where_they_did() {
    let r = Randomization { leg_length: [1.2, 1.2], leg_width: [0.8, 0.8], ..Randomization::NOMINAL };
    let mut long = BipedalWalker::new(with(r));
    let mut plain = BipedalWalker::new(EnvConfig::default());
    long.reset(4);
    plain.reset(4);
    let (p, w) = (long.perturbation(), long.world());
    assert_eq!((p.leg_length, p.leg_width), (1.2, 0.8));
    for k in 0..4 {
        let ([lw, lh], [nw, nh]) = (w.leg_half_extents(k), plain.world().leg_half_extents(k));
        assert!((lw - 0.8 * nw).abs() < 1e-6 && (lh - 1.2 * nh).abs() < 1e-6, "leg {k}: {lw}×{lh} against {nw}×{nh}");
    }
    let (hl, hp) = (w.body_pose(w.robot.hull).y, plain.world().body_pose(plain.world().robot.hull).y);
    assert!(hl > hp + 0.1, "the hull starts higher on longer legs: {hl} against {hp}");
    assert!((lowest_foot(&long) - lowest_foot(&plain)).abs() < 1e-3, "{} {}", lowest_foot(&long), lowest_foot(&plain));
    let geometry = with(Randomization { leg_length: [0.9, 1.1], leg_width: [0.8, 1.2], ..Randomization::NOMINAL });
    assert_ne!(trajectory_checksum(&geometry, 3, 300), trajectory_checksum(&EnvConfig::default(), 3, 300));
    // The geometry is drawn last: the other factors and the solver are drawn as without it.
    let factors = Randomization { friction: [0.7, 1.3], solvers: vec![[4, 12], [1, 32]], ..Randomization::NOMINAL };
    let mut a = BipedalWalker::new(with(factors.clone()));
    let mut b = BipedalWalker::new(with(Randomization { leg_length: [0.9, 1.1], ..factors }));
    for seed in 0..10 {
        a.reset(seed);
        b.reset(seed);
        let (pa, pb) = (a.perturbation(), b.perturbation());
        assert_eq!((pa.friction, pa.solver), (pb.friction, pb.solver));
        assert!((0.9..=1.1).contains(&pb.leg_length) && pa.leg_length == 1.0, "{pb:?}");
    }
    let e = with(Randomization { leg_length: [0.4, 1.0], ..Randomization::NOMINAL }).validate().unwrap_err();
    assert!(e.contains("physics.randomize.leg_length"), "{e}");
}

#[test]
fn a_slop_range_draws_one_slop_per_episode_each_the_same_as_setting_it_directly() {
    let range = with(Randomization { limit_slop: Some([0.0, 0.07]), ..Randomization::NOMINAL });
    let mut env = BipedalWalker::new(range.clone());
    let slops: Vec<f32> = (0..30)
        .map(|seed| {
            env.reset(seed);
            env.perturbation().limit_slop.expect("a slop per episode")
        })
        .collect();
    assert!(slops.iter().all(|s| (0.0..=0.07).contains(s)), "{slops:?}");
    assert!(slops.iter().any(|&s| s < 0.02) && slops.iter().any(|&s| s > 0.05), "{slops:?}");
    // Drawn last: the other factors' draws are as without it.
    let dynamics = Randomization { friction: [0.7, 1.3], torque: [0.8, 1.2], ..Randomization::NOMINAL };
    let mut a = BipedalWalker::new(with(dynamics.clone()));
    let mut b = BipedalWalker::new(with(Randomization { limit_slop: Some([0.0, 0.07]), ..dynamics }));
    for seed in 0..10 {
        a.reset(seed);
        b.reset(seed);
        let (pa, pb) = (a.perturbation(), b.perturbation());
        assert_eq!((pa.friction, pa.torque, pa.limit_slop), (pb.friction, pb.torque, None), "seed {seed}");
    }
    // A range of one value: the bits of setting that slop directly; of zero, the nominal bits.
    let only = |s: f32| with(Randomization { limit_slop: Some([s, s]), ..Randomization::NOMINAL });
    let direct = EnvConfig {
        physics: PhysicsSettings { limit_slop: 0.0349, ..PhysicsSettings::default() },
        ..EnvConfig::default()
    };
    let nominal = trajectory_checksum(&EnvConfig::default(), 0, 800);
    assert_eq!(trajectory_checksum(&only(0.0349), 0, 800), trajectory_checksum(&direct, 0, 800));
    assert_ne!(trajectory_checksum(&direct, 0, 800), nominal);
    assert_eq!(trajectory_checksum(&only(0.0), 0, 800), nominal);
    // Left out of the JSON while none; bad ranges are refused by name and value.
    assert!(!serde_json::to_string(&Randomization::NOMINAL).unwrap().contains("limit_slop"));
    for (bad, says) in [
        ([0.05, 0.01], "low end 0.05 is above its high end 0.01"),
        ([0.0, 0.2], "physics.randomize.limit_slop"),
        ([f32::NAN, 0.05], "physics.randomize.limit_slop"),
        ([-0.01, 0.05], "physics.randomize.limit_slop"),
    ] {
        let e = with(Randomization { limit_slop: Some(bad), ..Randomization::NOMINAL }).physics.validate().unwrap_err();
        assert!(e.contains(says), "{bad:?}: {e}");
    }
}

#[test]
fn kicks_to_the_hull_are_drawn_per_seed_from_their_own_stream_and_act() {
    let kicked = |sd: [f32; 2]| with(Randomization { hull_kick: Some(sd), ..Randomization::NOMINAL });
    let nominal = trajectory_checksum(&EnvConfig::default(), 0, 800);
    // No kick at all: every bit as the nominal physics; a kick: another walk, the same each time.
    assert_eq!(trajectory_checksum(&kicked([0.0, 0.0]), 0, 800), nominal);
    let a = trajectory_checksum(&kicked([0.05, 0.1]), 0, 800);
    assert_ne!(a, nominal);
    assert_eq!(trajectory_checksum(&kicked([0.05, 0.1]), 0, 800), a, "the same seed, the same kicks");
    // Their own stream: the terrain and the other factors' draws are those without kicks.
    let dynamics = Randomization { friction: [0.7, 1.3], torque: [0.8, 1.2], ..Randomization::NOMINAL };
    let mut plain = BipedalWalker::new(with(dynamics.clone()));
    let mut env = BipedalWalker::new(with(Randomization { hull_kick: Some([0.1, 0.2]), ..dynamics }));
    for seed in 0..5 {
        assert_eq!(plain.reset(seed), env.reset(seed), "seed {seed}: the kicks start with the first step");
        assert_eq!(plain.perturbation(), env.perturbation());
        assert_eq!(plain.terrain().y, env.terrain().y);
    }
    // Kicks of the size the walker's gait must recover from cost the heuristic walker return.
    let returns = |config: &EnvConfig| {
        let mut env = BipedalWalker::new(config.clone());
        (0..8u64)
            .map(|seed| {
                let mut h = walker_lab::env::Heuristic::new(walker_lab::env::HeuristicParams::tuned());
                let mut obs = env.reset(seed);
                let mut total = 0.0;
                loop {
                    let s = env.step(&h.act(&obs)).unwrap();
                    total += s.reward;
                    obs = s.obs;
                    if s.terminated || s.truncated {
                        break total;
                    }
                }
            })
            .sum::<f64>()
            / 8.0
    };
    let (calm, rough) = (returns(&EnvConfig::default()), returns(&kicked([0.3, 0.6])));
    assert!(rough < calm - 20.0, "heuristic mean {rough:.1} kicked, {calm:.1} without");
}

#[test]
fn a_kick_is_a_normal_draw_of_its_standard_deviation_and_bad_ones_are_refused_by_name() {
    let mut kicks = HullKicks::new([0.1, 0.4], walker_lab::random::Rng::new(3));
    let n = 20_000;
    let draws: Vec<[f32; 3]> = (0..n).map(|_| kicks.draw()).collect();
    for (axis, sd) in [(0, 0.1), (1, 0.1), (2, 0.4)] {
        let mean = draws.iter().map(|d| d[axis] as f64).sum::<f64>() / n as f64;
        let var = draws.iter().map(|d| (d[axis] as f64 - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 4.0 * sd / (n as f64).sqrt(), "axis {axis}: mean {mean}");
        assert!((var.sqrt() / sd - 1.0).abs() < 0.03, "axis {axis}: sd {} against {sd}", var.sqrt());
    }
    assert_ne!(draws[0][0], draws[0][1], "each axis its own draw");
    // Left out of the JSON while none; out of range or not a number, refused by name and value.
    assert!(!serde_json::to_string(&Randomization::NOMINAL).unwrap().contains("hull_kick"));
    for bad in [[-0.1, 0.2], [0.1, 1.5], [f32::NAN, 0.1]] {
        let e = with(Randomization { hull_kick: Some(bad), ..Randomization::NOMINAL }).physics.validate().unwrap_err();
        assert!(e.contains("physics.randomize.hull_kick"), "{bad:?}: {e}");
    }
}
