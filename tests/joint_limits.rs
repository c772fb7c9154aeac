//! The episode's count of steps at each joint limit (`EpisodeReport::limit_steps`), which tells a
//! gait that holds a hip against its limit (one that seldom carries over to Box2D) from one that
//! does not.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::{limit_shares, run_episode, AT_LIMIT};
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
