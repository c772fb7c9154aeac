//! Prints our observation beside Gymnasium's for the first steps of the normal fixture's
//! replay, component by component (a debugging aid for `docs/PHYSICS.md`).
use walker_lab::env::{BipedalWalker, EnvConfig, PhysicsSettings, RecordedDraws};

fn main() {
    let physics: PhysicsSettings =
        std::env::args().nth(1).map(|s| serde_json::from_str(&s).expect("physics JSON")).unwrap_or_default();
    let steps: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(12);
    let all: serde_json::Value = serde_json::from_str(include_str!("../tests/fixtures/bipedal_fixtures.json")).unwrap();
    let entry = &all[0];
    let mut draws = RecordedDraws::from_json(&entry["rng_calls_in_order"]).unwrap();
    let mut env = BipedalWalker::new(EnvConfig { physics, ..EnvConfig::default() });
    let mut obs = env.reset_with(&mut draws);
    let trace = entry["heuristic_trace_first_200"].as_array().unwrap();
    let f = |v: &serde_json::Value| -> Vec<f32> {
        v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
    };
    for (t, s) in trace.iter().enumerate().take(steps) {
        if t > 0 {
            let a = f(&s["action"]);
            obs = env.step(&[a[0], a[1], a[2], a[3]]).unwrap().obs;
        }
        let want = f(&s["obs"]);
        print!("t={:>3}", t + 1);
        for i in 0..14 {
            print!(" {:>6.3}/{:<6.3}", obs[i], want[i]);
        }
        println!();
    }
}
