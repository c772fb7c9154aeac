#![cfg(not(target_arch = "wasm32"))]
//! The command line end to end: a tiny train → eval → sweep, and bad input refused with a clear
//! message and a non-zero exit, without writing anything half-done.

mod common;
use common::cli::{tmp, wl};
use std::process::Output;

/// The report's folder for PPO `tuned`'s runs: `lambda=` the preset's λ, as `wl report` writes it.
fn ppo_tuned_lambda_dir() -> String {
    use walker_lab::algo::{Algo, AlgoConfig, Preset};
    match AlgoConfig::preset(Algo::Ppo, Preset::Tuned) {
        AlgoConfig::Ppo(c) => format!("lambda={}", c.lambda.to_string().parse::<f64>().expect("a number")),
        other => panic!("PPO's preset is {other:?}"),
    }
}

fn refused(args: &[&str], needle: &str) {
    let o = wl(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} should fail");
    assert!(err.contains(needle), "{args:?}: stderr {err:?} does not mention {needle:?}");
}

#[test]
fn periodic_evaluation_keeps_the_best_policy_and_scores_it_on_held_out_seeds() {
    let out = tmp("best");
    let o = wl(&[
        "train",
        "--algo",
        "ppo",
        "--preset",
        "tuned",
        "--steps",
        "12288",
        "--eval-every",
        "1",
        "--eval-episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // 12288 steps are three iterations of 16 × 256: one evaluation after each.
    let evals = summary["evaluations"].as_array().unwrap();
    assert_eq!(evals.len(), 3, "{summary}");
    let best_mean = evals.iter().map(|e| e["mean"].as_f64().unwrap()).fold(f64::MIN, f64::max);
    assert_eq!(summary["best"]["at"]["mean"].as_f64().unwrap(), best_mean);
    assert_eq!(summary["best"]["eval"]["episodes"], 2);
    // Each evaluation records the share of steps each joint spent at its two limits.
    for e in evals {
        let shares = e["at_limit"].as_array().unwrap_or_else(|| panic!("{e}"));
        assert_eq!(shares.len(), 4, "{e}");
        assert!(shares.iter().flat_map(|j| j.as_array().unwrap()).all(|v| (0.0..=1.0).contains(&v.as_f64().unwrap())));
    }
    // The best policy is a valid policy file that eval plays, and eval gives the same shares.
    let best = out.join("best-policy.json");
    let o = wl(&["eval", "--policy", best.to_str().unwrap(), "--episodes", "2", "--first-seed", "1000000", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let eval: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().last().unwrap()).unwrap();
    assert_eq!(eval["joints"], serde_json::json!(["hip 0", "knee 0", "hip 1", "knee 1"]), "{eval}");
    assert_eq!(eval["at_limit"], summary["best"]["at"]["at_limit"], "{eval}");
    let text = String::from_utf8_lossy(&wl(&["eval", "--policy", best.to_str().unwrap(), "--episodes", "2"]).stdout)
        .to_string();
    assert!(text.contains("steps at a joint limit (lower / upper): hip 0 "), "{text}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn train_writes_its_outputs_and_eval_reads_the_policy() {
    let out = tmp("train");
    let o = wl(&[
        "train",
        "--algo",
        "a2c",
        "--preset",
        "tuned",
        "--steps",
        "600",
        "--eval-episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["metrics.jsonl", "episodes.csv", "policy.json", "rewards.svg", "run.json", "summary.json"] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    let last: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    assert_eq!(last["summary"], "train");
    // 16 envs step in lock-step, so the budget is met to within one step of each.
    let steps = last["run"]["env_steps"].as_u64().unwrap();
    assert!((600..616).contains(&steps), "{steps}");
    let policy = out.join("policy.json");
    let o = wl(&["eval", "--policy", policy.to_str().unwrap(), "--episodes", "3", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let last: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    // `solved` follows from the printed result (see the test on the rule below).
    let (n, mean) = (last["result"]["episodes"].as_u64().unwrap(), last["result"]["mean"].as_f64().unwrap());
    assert_eq!(n, 3);
    assert_eq!(last["solved"], n >= 100 && mean >= 300.0, "{last}");

    // A corrupted copy is refused by eval.
    let text = std::fs::read_to_string(&policy).unwrap();
    let bad = out.join("bad.json");
    std::fs::write(&bad, &text[..text.len() - 40]).unwrap();
    refused(&["eval", "--policy", bad.to_str().unwrap()], "not a policy file");
    let _ = std::fs::remove_dir_all(&out);
}

/// A policy that scores ≥ 300 on a few episodes is not yet solved: Gymnasium's rule needs the
/// mean over at least 100. The fixture is the best policy of the report's tuned PPO run, seed 1,
/// of 2026-12-18 (tests/fixtures/README.md), solved on seeds 0..100 (mean 315.1), so both
/// halves of the rule show.
#[test]
fn a_policy_is_solved_only_by_its_mean_over_at_least_100_episodes() {
    let policy = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/ppo-tuned-seed1-policy.json");
    let last_json = |o: &Output| -> serde_json::Value {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().last().unwrap()).unwrap()
    };
    let few = last_json(&wl(&["eval", "--policy", policy, "--episodes", "3", "--json"]));
    assert!(few["result"]["mean"].as_f64().unwrap() >= 300.0, "{few}");
    assert_eq!(few["solved"], false, "{few}");
    let o = wl(&["eval", "--policy", policy, "--episodes", "3"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("not solved (needs mean ≥ 300 over ≥ 100 episodes)"), "{text}");
    let hundred = last_json(&wl(&["eval", "--policy", policy, "--episodes", "100", "--json"]));
    assert!(hundred["result"]["mean"].as_f64().unwrap() >= 300.0, "{hundred}");
    assert_eq!(hundred["solved"], true, "{hundred}");
}

#[test]
fn bad_flags_are_refused_with_the_reason() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    refused(&["train", "--algo", "ppo", "--lambda", "1.5", "--out", o], "lambda");
    refused(&["train", "--algo", "ppo", "--gamma", "0", "--out", o], "gamma");
    refused(&["train", "--algo", "ppo", "--lr", "-1", "--out", o], "actor_lr");
    refused(&["train", "--algo", "ppo", "--lr", "NaN", "--out", o], "actor_lr");
    refused(&["train", "--algo", "ppo", "--set", "{not json", "--out", o], "--set");
    refused(&["train", "--algo", "ppo", "--set", "{\"minibatch_size\": 0}", "--out", o], "minibatch_size");
    refused(&["train", "--algo", "q-learning", "--lambda", "0.9", "--out", o], "λ");
    refused(&["train", "--algo", "sarsa", "--out", o], "sarsa");
    refused(&["train", "--algo", "ppo", "--physics", "{\"substeps\": 0}", "--out", o], "substeps");
    refused(&["eval", "--policy", "/no/such/file.json"], "/no/such/file.json");
    refused(&["sweep", "--algo", "ppo", "--values", "0.5,2", "--out", o], "lambda = 2");
    assert!(!out.exists(), "a refused command must not create its output directory");
}

#[test]
fn a_tiny_sweep_writes_the_plot_and_the_table() {
    let out = tmp("sweep");
    let o = wl(&[
        "sweep",
        "--algo",
        "q-learning",
        "--preset",
        "tuned",
        "--values",
        "0.1,0.5",
        "--seeds",
        "2",
        "--iterations",
        "3",
        "--eval-every",
        "0",
        "--eval-episodes",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("| 0.1 | 2 |") && table.contains("| 0.5 | 2 |"), "{table}");
    assert!(out.join("sweep.svg").exists() && out.join("runs/alpha=0.5/seed2/policy.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn report_quick_runs_the_whole_pipeline_and_resumes() {
    let runs = tmp("report-runs");
    let doc = tmp("report-doc");
    let out = doc.join("REPORT.md");
    let args = ["report", "--quick", "--seeds", "1", "--runs", runs.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let o = wl(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    for needle in [
        "## Figure 3",
        "## Table 1",
        "| ppo | λ = 0.99 | 10377.0 |", // the study's own number beside ours
        "| a2c | λ = 0.99 | iteration 1 |",
        "## The tuned presets: solving",
        "ppo (hardcore)",
        "## The honest re-run: fresh seeds, an untouched test block",
        "| ppo | 101 |", // a fresh seed, scored on the test block
        "| a2c | 101 |",
        "## What agrees with the study",
        "This is a `--quick` report",
    ] {
        assert!(text.contains(needle), "REPORT.md lacks {needle:?}:\n{text}");
    }
    for fig in ["q-learning-paper/sweep.svg", "a2c-paper/sweep_mean.svg", "ppo-paper/sweep.svg", "ppo-tuned/table.md"] {
        assert!(doc.join("report").join(fig).exists(), "{fig} missing");
    }
    // A second call reuses every run of the first.
    let first = String::from_utf8_lossy(&o.stderr);
    let planned: usize = first
        .split_once("report --quick: ")
        .and_then(|(_, rest)| rest.split_once(" runs"))
        .and_then(|(n, _)| n.parse().ok())
        .unwrap_or_else(|| panic!("no run count in {first:?}"));
    assert!(planned > 0, "{first}");
    assert_eq!(first.matches("(already done)").count(), 0, "{first}");
    let o = wl(&args);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("(already done)").count(), planned, "{err}");
    // A Gymnasium score cached beside a best policy is read with no venv in reach (run from a
    // directory without one), and the scores not taken yet are named as missing, with the fix.
    let run = runs.join("ppo-tuned-fresh").join(ppo_tuned_lambda_dir()).join("seed101");
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("result.json")).unwrap()).unwrap();
    let policy = std::fs::read(run.join("best-policy.json")).unwrap();
    let cache = serde_json::json!({
        "policy": walker_lab::hash::Fnv1a::hex_of(&policy),
        "episodes": result["eval_episodes"],
        "first_seed": result["test_first_seed"],
        "hardcore": false,
        "env": "BipedalWalker-v3",
        "env_per_episode": true,
        "result": {"episodes": result["eval_episodes"], "mean": 123.4, "std": 5.6, "share_300": 0.0,
                   "share_fell": 0.25, "mean_length": 777.0}
    });
    std::fs::write(run.join("gymnasium.json"), cache.to_string()).unwrap();
    // Another run's score not taken yet (or taken above, if this machine has the venv: dropped).
    let _ =
        std::fs::remove_file(runs.join("a2c-tuned-fresh").join("lambda=0.9").join("seed101").join("gymnasium.json"));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_walker-lab")).args(args).current_dir(&doc).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("Gymnasium scores not taken yet are skipped") && err.contains("scripts/gymnasium.sh"),
        "{err}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("| 123.4 ± 5.6, 0%, 25%, 777 |"), "the cached score is not in REPORT.md:\n{text}");
    assert!(text.contains("Gymnasium scores not taken yet are missing"), "{text}");
    // A part not asked for whose stored runs are of other settings (as after a preset changes)
    // is left out and named, and not run again behind `--only`: its file stays as it was.
    let stale = runs.join("ppo-tuned-hardcore").join(ppo_tuned_lambda_dir()).join("seed1").join("result.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stale).unwrap()).unwrap();
    let config = v["config"].as_str().unwrap().to_string();
    v["config"] = serde_json::json!(config.replace("\"epochs\":4", "\"epochs\":5"));
    assert_ne!(v["config"].as_str().unwrap(), config, "{config}");
    let before = v.to_string();
    std::fs::write(&stale, &before).unwrap();
    let only = [&args[..], &["--only", "q-learning"]].concat();
    let o = wl(&only);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("report: ppo-tuned-hardcore is left out") && err.contains("`--only hardcore`"), "{err}");
    assert_eq!(std::fs::read_to_string(&stale).unwrap(), before, "the stale run was run again");
    assert!(!std::fs::read_to_string(&out).unwrap().contains("ppo (hardcore)"));
    let _ = std::fs::remove_dir_all(&runs);
    let _ = std::fs::remove_dir_all(&doc);
}

#[test]
fn replay_takes_a_recorded_gymnasium_trace_and_refuses_a_bad_one_by_step_and_field() {
    // A trace that scripts/motor_load.py recorded in Gymnasium: the hips split at full torque.
    let good = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/transfer/motor-load/traces/split-1.0.json");
    let o = wl(&["replay", "--trace", good, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    let summary: serde_json::Value = serde_json::from_str(out.lines().last().unwrap()).unwrap();
    assert_eq!(summary["compared"], 51, "{summary}");
    // The first step is the fixture's start, which the port matches.
    assert!(summary["steps_within_tolerance"].as_u64().unwrap() >= 1, "{summary}");

    let dir = tmp("trace");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    let obs = vec![0.0; 24];
    for (text, needle) in [
        (
            serde_json::json!([{ "action": [0, 0, 0, 0], "obs": [0, 0, 0] }]).to_string(),
            "step 0: \"obs\" has 3 numbers, not 24",
        ),
        (
            serde_json::json!([{ "action": [0, 0, 0, 0], "obs": obs }, { "action": [0, "x", 0, 0], "obs": obs }])
                .to_string(),
            "step 1: \"action\"",
        ),
        ("[]".to_string(), "no steps"),
        ("{".to_string(), "not JSON"),
    ] {
        std::fs::write(&bad, text).unwrap();
        refused(&["replay", "--trace", bad.to_str().unwrap()], needle);
    }
    refused(&["replay", "--trace", "/nonexistent/trace.json"], "--trace /nonexistent/trace.json");
}

#[test]
fn replay_states_reads_a_box2d_recording_and_refuses_bad_input_by_name() {
    // The committed 200 steps of a falling gait (tests/replay_box2d.rs).
    let good = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/box2d_states.json");
    for extra in [&[][..], &["--floor"][..]] {
        let o = wl(&[&["replay", "--states", good, "--json", "--worst", "3"][..], extra].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        let lines: Vec<serde_json::Value> = out.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        let summary = lines.last().unwrap();
        assert_eq!(
            (summary["steps"].as_u64(), summary["floor"].as_bool()),
            (Some(200), Some(!extra.is_empty())),
            "{summary}"
        );
        assert_eq!(lines.iter().filter(|l| l.get("worst").is_some()).count(), 3);
        let all = lines.iter().find(|l| l["steps"] == "all steps").unwrap();
        let w = all["error"]["hull_velocity_mean"][2].as_f64().unwrap();
        // Box2D's states: our error is well above the teleport's own floor.
        assert!(if extra.is_empty() { w > 0.2 } else { w < 0.1 }, "{extra:?}: hull ω error {w}");
    }
    let dir = tmp("states");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"format":"walker-lab-box2d-states","version":7,"hardcore":false,"episodes":[]}"#).unwrap();
    refused(&["replay", "--states", bad.to_str().unwrap()], "version 7 is not supported");
    refused(&["replay", "--states", "/nonexistent/states.json"], "--states /nonexistent/states.json");
    refused(&["replay", "--floor"], "--states");
    refused(&["replay", "--states", good, "--trace", good], "cannot be used with");
}

#[test]
fn a_non_finite_flag_and_a_minibatch_larger_than_the_rollout_are_refused_by_name() {
    for (flag, v, knob) in [("--lr", "nan", "actor_lr"), ("--gamma", "inf", "gamma"), ("--lambda", "-inf", "lambda")] {
        let arg = format!("{flag}={v}");
        refused(&["train", "--algo", "ppo", &arg, "--steps", "10", "--out", "/nonexistent/x"], &format!("{flag} "));
        refused(
            &["train", "--algo", "ppo", &arg, "--steps", "10", "--out", "/nonexistent/x"],
            &format!("not a finite number (it sets {knob})"),
        );
    }
    refused(&["train", "--algo", "q-learning", "--lr", "NaN", "--out", "/nonexistent/x"], "(it sets alpha)");
    refused(
        &["train", "--algo", "ppo", "--set", r#"{"minibatch_size":5000}"#, "--steps", "10", "--out", "/nonexistent/x"],
        "minibatch_size: 5000 is larger than a rollout of 4096 steps (num_envs 16 × rollout_steps 256)",
    );
}

#[test]
fn a_run_forced_to_diverge_stops_naming_the_iteration_and_keeps_its_best_policy() {
    let out = tmp("diverge");
    let o = out.to_str().unwrap();
    // An absurd learning rate: PPO's log-std runs away within a few iterations (with 10 epochs:
    // the preset's 4 took more than the 40 iterations below).
    let args = [
        "train",
        "--algo",
        "ppo",
        "--preset",
        "tuned",
        "--lr",
        "1",
        "--critic-lr",
        "1",
        "--set",
        r#"{"epochs":10}"#,
        "--iterations",
        "40",
        "--eval-every",
        "2",
        "--eval-episodes",
        "2",
        "--out",
        o,
    ];
    let r = wl(&args);
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(!r.status.success(), "a diverged run exits non-zero");
    assert!(err.contains("diverged at iteration "), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let why = summary["diverged"].as_str().expect("summary.json says why");
    assert!(why.starts_with("diverged at iteration ") && why.ends_with("is not finite"), "{why}");
    let at: u64 = why["diverged at iteration ".len()..].split(':').next().unwrap().parse().unwrap();
    // Iterations count from 0; the one that diverged is the last counted.
    assert!(at < 40 && summary["iterations"].as_u64() == Some(at + 1), "{summary}");
    // The last finite policy is the best one; the diverged final networks are not written.
    assert!(out.join("best-policy.json").exists() && !out.join("policy.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}
