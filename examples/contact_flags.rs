//! How often the shins' contact flags read 0 while the shin touches the ground, with Gymnasium's
//! flag semantics replayed (`PhysicsSettings::box2d_contact_flags`), for policies driving the
//! env: the figure issue 13 measured in Box2D (leg 1 flag 0 on 36–41% of steps).
//!   cargo run --release --example contact_flags -- POLICY.json [EPISODES]

use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::env::{BipedalWalker, EnvConfig, PhysicsSettings};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: contact_flags POLICY.json [EPISODES]");
    let episodes: u64 = args.get(2).map_or(5, |n| n.parse().expect("EPISODES is a number"));
    let text = std::fs::read_to_string(path).expect("a readable policy file");
    let policy = PolicyFile::from_json(&text).and_then(|f| f.policy()).expect("a valid policy file");
    let physics = PhysicsSettings { box2d_contact_flags: true, ..PhysicsSettings::default() };
    let mut env = BipedalWalker::new(EnvConfig { physics, ..EnvConfig::default() });
    let (mut steps, mut touch, mut flag) = (0u64, [0u64; 2], [0u64; 2]);
    for seed in 0..episodes {
        let mut obs = env.reset(seed);
        loop {
            let s = env.step(&policy.act(&obs)).expect("finite actions");
            steps += 1;
            let shins = [env.world().robot.leg_colliders[1], env.world().robot.leg_colliders[3]];
            for leg in 0..2 {
                touch[leg] += env.world().touching(shins[leg]) as u64;
                flag[leg] += env.leg_contact()[leg] as u64;
            }
            obs = s.obs;
            if s.terminated || s.truncated {
                break;
            }
        }
    }
    let pct = |n: u64| 100.0 * n as f64 / steps as f64;
    println!(
        "{path}: {episodes} episodes, {steps} steps: leg 1 touches {:.0}%, flag set {:.0}%; leg 2 touches {:.0}%, flag set {:.0}%",
        pct(touch[0]),
        pct(flag[0]),
        pct(touch[1]),
        pct(flag[1])
    );
}
