//! What more training does to a stopped run's policy (an analysis aid for `docs/solve/polish/`):
//! `polish CHECKPOINT STEPS MODE OUT_POLICY`. Loads a run's `checkpoint.json` (as `wl train
//! --until-solved` leaves it at its stop), trains STEPS more env steps, and writes the
//! deterministic policy to OUT_POLICY as `wl train` writes `policy.json`. MODE:
//! - `continue`: the run's own config, so the run as it would have gone on;
//! - `anneal`: the learning rates ramp linearly from their value at the stop to 0 over the STEPS
//!   (base rates and `total_steps` re-set so that the annealing formula gives that ramp).
//!
//! It runs on every core (`native::install_threads`); the bits are the same on any number.
use serde_json::Value;
use walker_lab::algo::checkpoint::Checkpoint;
use walker_lab::algo::config::AlgoConfig;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::trainer::Trainer;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: polish CHECKPOINT STEPS continue|anneal OUT_POLICY";
    let [checkpoint, steps, mode, out] = args.as_slice() else { panic!("{usage}") };
    let steps: u64 = steps.parse().unwrap_or_else(|e| panic!("STEPS {steps}: {e}"));
    assert!(steps > 0, "STEPS 0: give at least 1");
    let text = std::fs::read_to_string(checkpoint).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
    let c = Checkpoint::from_json(&text).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
    walker_lab::native::install_threads(std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut trainer = Trainer::from_checkpoint(&c).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
    let at = trainer.global_step();
    match mode.as_str() {
        "continue" => {}
        "anneal" => {
            let mut json: Value = trainer.config().to_json();
            let f = |v: &Value, k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{checkpoint}: config has no {k}"));
            let total = f(&json, "total_steps");
            assert!(json["anneal_lr"] == Value::Bool(true), "{checkpoint}: the run does not anneal its learning rate");
            // The rate at the stop, then base' (1 - g/T') with T' = g + STEPS: from it down to 0.
            let now = (1.0 - at as f64 / total).max(0.0);
            let scale = now * (at + steps) as f64 / steps as f64;
            for k in ["actor_lr", "critic_lr"] {
                json[k] = Value::from(f(&json, k) * scale);
            }
            json["total_steps"] = Value::from(at + steps);
            let config = AlgoConfig::from_stored(c.algo, &json).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
            trainer.set_config(&config).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
        }
        other => panic!("MODE {other}: continue or anneal ({usage})"),
    }
    trainer.train(steps).unwrap_or_else(|e| panic!("{checkpoint}: {e}"));
    if let Some(why) = trainer.diverged() {
        panic!("{checkpoint}: diverged: {why}");
    }
    let file = PolicyFile::from_trainer(&trainer, None, &c.env, c.seed).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(out, file.to_json()).unwrap_or_else(|e| panic!("{out}: {e}"));
    println!("{checkpoint}: {mode} from {at} to {} env steps -> {out}", trainer.global_step());
}
