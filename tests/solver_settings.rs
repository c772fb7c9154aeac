//! rapier's contact and solver settings exposed as physics knobs (`contact_hz`,
//! `contact_damping`, `stabilization_iterations`, `contact_recycling`): unset, the bits and the
//! JSON are as before; rapier's own values written out give the same bits; each one acts; bad
//! values are refused by name.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::trajectory_checksum;
use walker_lab::env::terrain::TERRAIN_HEIGHT;
use walker_lab::env::{BipedalWalker, EnvConfig, PhysicsSettings, Randomization};

fn with(physics: PhysicsSettings) -> EnvConfig {
    EnvConfig { physics, ..EnvConfig::default() }
}

fn parse(json: &str) -> PhysicsSettings {
    serde_json::from_str(json).unwrap_or_else(|e| panic!("{json}: {e}"))
}

#[test]
fn unset_or_written_out_as_rapiers_own_values_they_leave_the_bits_and_the_json_alone() {
    let json = serde_json::to_string(&PhysicsSettings::default()).unwrap();
    for key in ["contact_hz", "contact_damping", "stabilization_iterations", "contact_recycling"] {
        assert!(!json.contains(key), "{key} in {json}");
    }
    let nominal = trajectory_checksum(&EnvConfig::default(), 0, 1600);
    let rapiers =
        parse(r#"{"contact_hz":60,"contact_damping":10,"stabilization_iterations":1,"contact_recycling":true}"#);
    assert_eq!(trajectory_checksum(&with(rapiers), 0, 1600), nominal);
    for changed in [
        r#"{"contact_hz":240}"#,
        r#"{"contact_damping":1}"#,
        r#"{"stabilization_iterations":4}"#,
        r#"{"contact_recycling":false}"#,
    ] {
        assert_ne!(trajectory_checksum(&with(parse(changed)), 0, 1600), nominal, "{changed} changes nothing");
    }
}

/// The deepest a shin's lower end gets below the flat start pad over the first `steps` steps with
/// the knees held straight and the hips still (the robot stands on the pad, then sags).
fn deepest_foot(physics: PhysicsSettings, steps: usize) -> f32 {
    let mut env = BipedalWalker::new(with(physics));
    env.reset(0);
    let mut deepest = f32::INFINITY;
    for _ in 0..steps {
        env.step(&[0.0, 0.3, 0.0, 0.3]).unwrap();
        let w = env.world();
        for k in [1, 3] {
            let pose = w.body_pose(w.robot.legs[k]);
            let [half_w, half_h] = w.leg_half_extents(k);
            // The shin's lowest corner.
            let low = pose.y - half_h * pose.angle.cos().abs() - half_w * pose.angle.sin().abs();
            deepest = deepest.min(low - TERRAIN_HEIGHT as f32);
        }
    }
    deepest
}

#[test]
fn a_softer_ground_lets_the_feet_sink_deeper() {
    let nominal = deepest_foot(PhysicsSettings::default(), 40);
    let soft = deepest_foot(parse(r#"{"contact_hz":3}"#), 40);
    assert!(soft < nominal - 0.005, "deepest foot: {soft} m with a 3 Hz ground, {nominal} m by default");
}

#[test]
fn bad_values_are_refused_by_name() {
    for (json, needle) in [
        (r#"{"contact_hz":0}"#, "contact_hz"),
        (r#"{"contact_hz":-5}"#, "contact_hz"),
        (r#"{"contact_damping":0}"#, "contact_damping"),
        (r#"{"stabilization_iterations":65}"#, "stabilization_iterations"),
    ] {
        let e = match serde_json::from_str::<PhysicsSettings>(json) {
            Ok(p) => p.validate().expect_err(json),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(needle), "{json}: {e}");
    }
    let nan = PhysicsSettings { contact_hz: Some(f32::NAN), ..PhysicsSettings::default() };
    let e = nan.validate().unwrap_err();
    assert!(e.contains("contact_hz") && e.contains("NaN"), "{e}");
}

#[test]
fn a_list_of_grounds_draws_one_per_episode_and_each_is_the_same_as_setting_it_directly() {
    let across: Randomization = serde_json::from_str(r#"{"grounds":[[60,10],[10,2]]}"#).unwrap();
    let randomized = |r: Randomization| with(PhysicsSettings { randomize: Some(r), ..PhysicsSettings::default() });
    let mut env = BipedalWalker::new(randomized(across.clone()));
    let grounds: Vec<_> = (0..40)
        .map(|seed| {
            env.reset(seed);
            env.perturbation().ground.expect("a ground per episode")
        })
        .collect();
    assert!(grounds.contains(&[60.0, 10.0]) && grounds.contains(&[10.0, 2.0]), "{grounds:?}");
    // Drawn after every other factor: adding grounds leaves the solvers' draws as they were.
    let solvers = Randomization { solvers: vec![[4, 12], [1, 32]], ..Randomization::NOMINAL };
    let mut a = BipedalWalker::new(randomized(solvers.clone()));
    let mut b = BipedalWalker::new(randomized(Randomization { grounds: vec![[60.0, 10.0], [10.0, 2.0]], ..solvers }));
    for seed in 0..10 {
        a.reset(seed);
        b.reset(seed);
        assert_eq!(a.perturbation().solver, b.perturbation().solver, "seed {seed}");
    }
    // Only rapier's own ground: the nominal bits; only a softer one: the bits of setting it directly.
    let nominal = trajectory_checksum(&EnvConfig::default(), 0, 800);
    let only = |g: [f32; 2]| randomized(Randomization { grounds: vec![g], ..Randomization::NOMINAL });
    assert_eq!(trajectory_checksum(&only([60.0, 10.0]), 0, 800), nominal);
    let direct = with(parse(r#"{"contact_hz":10,"contact_damping":2}"#));
    assert_eq!(trajectory_checksum(&only([10.0, 2.0]), 0, 800), trajectory_checksum(&direct, 0, 800));
    assert_ne!(trajectory_checksum(&direct, 0, 800), nominal);
    // The JSON of a randomisation without grounds is as before; a bad ground is refused by place.
    assert!(!serde_json::to_string(&Randomization::across_solvers()).unwrap().contains("grounds"));
    let bad: Randomization = serde_json::from_str(r#"{"grounds":[[60,10],[10,0]]}"#).unwrap();
    let e = randomized(bad).validate().unwrap_err();
    assert!(e.contains("physics.randomize.grounds[1].contact_damping"), "{e}");
    let nan = Randomization { grounds: vec![[f32::NAN, 10.0]], ..Randomization::NOMINAL };
    let e = randomized(nan).validate().unwrap_err();
    assert!(e.contains("physics.randomize.grounds[0].contact_hz"), "{e}");
}
