//! The episode's count of steps at each joint limit (`EpisodeReport::limit_steps`), which tells a
//! gait that holds a hip against its limit (one that seldom carries over to Box2D) from one that
//! does not.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::{at_limit, hips_at_limit, knees_at_limit, limit_shares, run_episode, AT_LIMIT};
use walker_lab::env::physics::joint_limits;
use walker_lab::env::{BipedalWalker, EnvConfig};

#[test]
fn a_hip_driven_forward_all_episode_is_counted_at_its_upper_limit_and_the_shares_add_up() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    // Hip 1 driven forward at full torque, the other joints held: it swings to its upper limit
    // within a few steps and stays there.
    let mut angles = Vec::new();
    let forward = run_episode(&mut env, 4, |obs| {
        angles.push(obs[9]);
        [0.0, 0.0, 1.0, 0.0]
    });
    let [lo, hi] = joint_limits(2);
    let at_hi = forward.limit_steps[2][1];
    assert!(at_hi as f64 > 0.8 * forward.length as f64, "{forward:?}");
    assert_eq!(forward.limit_steps[2][0], 0, "{forward:?}");
    // Each count is the steps whose angle (the next observation's) is within AT_LIMIT of the limit.
    angles.remove(0);
    let counted = angles.iter().filter(|&&a| a >= hi - AT_LIMIT).count() as u32;
    assert!(counted == at_hi || counted + 1 == at_hi, "{counted} of the observed angles against {at_hi} counted");
    assert!(angles.iter().all(|&a| a > lo + AT_LIMIT));
    // And backwards: the lower limit (the walker soon falls over its own leg).
    let back = run_episode(&mut env, 4, |_| [0.0, 0.0, -1.0, 0.0]);
    assert!(back.limit_steps[2][0] as f64 > 0.6 * back.length as f64, "{back:?}");
    assert_eq!(back.limit_steps[2][1], 0, "{back:?}");
    // Shares are over all the episodes' steps together.
    let shares = limit_shares(&[forward.clone(), back.clone()]);
    let steps = (forward.length + back.length) as f64;
    assert_eq!(shares[2], [back.limit_steps[2][0] as f64 / steps, at_hi as f64 / steps]);
    assert_eq!(limit_shares(&[]), [[0.0; 2]; 4]);
}

#[test]
fn the_observation_tells_the_hips_at_a_limit_as_the_joints_do() {
    // Hip 0 driven backward and hip 1 forward, then both swung the other way: each hip meets
    // both of its limits, one hip at a time and both at once.
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(11);
    let mut seen = [0u32; 3];
    for t in 0..400 {
        let a = if (t / 40) % 2 == 0 { 1.0 } else { -1.0 };
        let step = env.step(&[-a, 0.0, a, 0.0]).unwrap();
        let by_joints =
            [0, 2].into_iter().filter(|&j| at_limit(j, env.world().joint(j).0).contains(&true)).count() as u32;
        assert_eq!(hips_at_limit(&step.obs), by_joints, "step {t}");
        seen[by_joints as usize] += 1;
        if step.terminated || step.truncated {
            break;
        }
    }
    assert!(seen.iter().all(|&n| n > 0), "steps with 0, 1 and 2 hips at a limit: {seen:?}");
    // The rule: within AT_LIMIT of a limit, or past it.
    let [lo, hi] = joint_limits(0);
    assert_eq!(at_limit(0, hi - AT_LIMIT), [false, true]);
    assert_eq!(at_limit(0, hi - 2.0 * AT_LIMIT), [false, false]);
    assert_eq!(at_limit(0, lo - 0.1), [true, false]);
}

#[test]
fn the_observation_tells_the_knees_at_a_limit_as_the_joints_do() {
    // Knee 0 folded and knee 1 straightened, then the other way round: each knee meets both of
    // its limits, one knee at a time and both at once. The observation carries a knee's angle
    // plus 1; `knees_at_limit` reads it back.
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(5);
    let mut seen = [0u32; 3];
    let mut met = [[false; 2]; 2];
    for t in 0..400 {
        let a = if (t / 25) % 2 == 0 { 1.0 } else { -1.0 };
        let b = if (t / 35) % 2 == 0 { -1.0 } else { 1.0 };
        let step = env.step(&[0.0, a, 0.0, b]).unwrap();
        let mut by_joints = 0;
        for (side, j) in [1, 3].into_iter().enumerate() {
            let at = at_limit(j, env.world().joint(j).0);
            by_joints += at.contains(&true) as u32;
            met[side][0] |= at[0];
            met[side][1] |= at[1];
        }
        assert_eq!(knees_at_limit(&step.obs), by_joints, "step {t}");
        seen[by_joints as usize] += 1;
        if step.terminated || step.truncated {
            break;
        }
    }
    assert!(seen.iter().all(|&n| n > 0), "steps with 0, 1 and 2 knees at a limit: {seen:?}");
    assert_eq!(met, [[true; 2]; 2], "each knee at each of its limits");
}
