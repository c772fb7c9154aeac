//! How a policy's joints come to their limits in our port (an analysis aid for
//! `scripts/fold_table.py` and `docs/PHYSICS.md`, *Knees that fold*):
//! `limit_arrivals FIRST_SEED EPISODES POLICY...`. For each policy file, the episodes on seeds
//! FIRST_SEED.. and one JSON line: the episodes' mean return, the
//! share that fell, the steps played, and per joint (hip 0, knee 0, hip 1, knee 1) the share of
//! steps within `NEAR` of its lower and its upper limit, the arrivals at a limit per 1000 steps (at
//! it after a step by `env::episodes::at_limit`, not before), and the mean joint speed in the step
//! before an arrival.
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::env::bipedal_walker::FALL_REWARD;
use walker_lab::env::episodes::at_limit;
use walker_lab::env::physics::joint_limits;
use walker_lab::env::BipedalWalker;

/// Within this much of a limit (rad), a joint is near it.
const NEAR: f32 = 0.05;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |i: usize, what: &str| -> u64 {
        let text = args.get(i).unwrap_or_else(|| panic!("usage: limit_arrivals FIRST_SEED EPISODES POLICY..."));
        text.parse().unwrap_or_else(|e| panic!("{what} {text}: {e}"))
    };
    let (first, count) = (number(0, "FIRST_SEED"), number(1, "EPISODES"));
    assert!(count > 0, "EPISODES 0: give at least 1");
    for path in &args[2..] {
        let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let file = PolicyFile::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
        let policy = file.policy().unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut env = BipedalWalker::new(file.env.nominal());
        let (mut ret, mut fell, mut steps) = (0f64, 0u32, 0u64);
        let (mut near, mut arrivals, mut speed) = ([[0u64; 2]; 4], [0u64; 4], [0f64; 4]);
        for seed in first..first + count {
            let mut obs = env.reset(seed);
            let mut before: [([bool; 2], f32); 4] = std::array::from_fn(|j| {
                let (angle, w) = env.world().joint(j);
                (at_limit(j, angle), w)
            });
            loop {
                let step = env.step(&policy.act(&obs)).unwrap_or_else(|e| panic!("{path}: seed {seed}: {e}"));
                obs = step.obs;
                ret += step.reward;
                steps += 1;
                for (j, prev) in before.iter_mut().enumerate() {
                    let (angle, w) = env.world().joint(j);
                    let [lo, hi] = joint_limits(j);
                    near[j][0] += (angle <= lo + NEAR) as u64;
                    near[j][1] += (angle >= hi - NEAR) as u64;
                    let now = at_limit(j, angle);
                    let arrived = now.iter().zip(prev.0).filter(|&(&at, was)| at && !was).count();
                    arrivals[j] += arrived as u64;
                    speed[j] += arrived as f64 * prev.1.abs() as f64;
                    *prev = (now, w);
                }
                if step.terminated || step.truncated {
                    fell += (step.terminated && step.reward == FALL_REWARD) as u32;
                    break;
                }
            }
        }
        let episodes = count as f64;
        let mean_speed: [f64; 4] = std::array::from_fn(|j| speed[j] / arrivals[j].max(1) as f64);
        println!(
            "{}",
            serde_json::json!({
                "policy": path, "episodes": episodes, "steps": steps,
                "port_mean": ret / episodes, "port_fell": fell as f64 / episodes,
                "near_share": near.map(|v| v.map(|v| v as f64 / steps as f64)),
                "arrivals_per_k": arrivals.map(|v| v as f64 * 1000.0 / steps as f64),
                "mean_speed_before_arrival": mean_speed,
            })
        );
    }
}
