#![cfg(not(target_arch = "wasm32"))]
//! `wl train --until-solved` (issue 16 §1, the time to solve): it needs periodic evaluations of
//! at least 100 episodes (the "solved" rule's), a run that never solves trains its whole
//! budget (its evaluations stopping once they cannot solve), and one that solves stops at its
//! first solving evaluation with the wall-clock, training, evaluation and test-evaluation
//! seconds apart.

mod common;
use common::cli::{tmp, wl};

fn summary(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// `wl ARGS --out OUT`, which must fail: its stderr.
fn refused(args: &[&str], out: &std::path::Path) -> String {
    let o = wl(&[args, &["--out", out.to_str().unwrap()]].concat());
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "{args:?} was not refused: {err}");
    err
}

/// A short A2C run with periodic evaluations and `--until-solved`, to add one flag to.
const RACING: [&str; 8] = ["train", "--algo", "a2c", "--steps", "100", "--eval-every", "5", "--until-solved"];

#[test]
fn until_solved_needs_periodic_evaluations_of_at_least_100_episodes() {
    let out = tmp("refused");
    let o = wl(&["train", "--algo", "a2c", "--steps", "100", "--until-solved", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("give --eval-every N"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let args =
        ["train", "--algo", "a2c", "--steps", "100", "--until-solved", "--eval-every", "5", "--eval-episodes", "10"];
    let o = wl(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--eval-episodes must be at least 100, got 10"), "{err}");
    assert!(!out.exists(), "a refused run writes nothing");
}

#[test]
fn solved_in_both_needs_until_solved_and_the_gymnasium_venv() {
    let out = tmp("both");
    let o = wl(&["train", "--algo", "a2c", "--steps", "100", "--solved-in", "both", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--until-solved"), "{}", String::from_utf8_lossy(&o.stderr));
    let o = wl(&["train", "--algo", "a2c", "--steps", "100", "--solved-in", "box2d", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("box2d"), "{}", String::from_utf8_lossy(&o.stderr));
    // Run from a directory without target/gymnasium-venv: refused before anything is written.
    let args =
        ["train", "--algo", "a2c", "--steps", "100", "--eval-every", "5", "--until-solved", "--solved-in", "both"];
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_walker-lab"))
        .args(args)
        .args(["--out", out.to_str().unwrap()])
        .current_dir(std::env::temp_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("no Gymnasium venv at target/gymnasium-venv"), "{err}");
    assert!(!out.exists(), "a refused run writes nothing");
}

#[test]
fn a_stop_margin_needs_until_solved_and_is_refused_out_of_range_naming_the_value() {
    let out = tmp("margin");
    let err = refused(&["train", "--algo", "a2c", "--steps", "100", "--stop-margin", "2"], &out);
    assert!(err.contains("--until-solved"), "{err}");
    for bad in ["-1", "51", "NaN", "two"] {
        let flag = format!("--stop-margin={bad}");
        let err = refused(&[&RACING[..], &[flag.as_str()]].concat(), &out);
        assert!(err.contains("--stop-margin") && err.contains(bad), "{bad}: {err}");
    }
    assert!(!out.exists(), "a refused run writes nothing");
}

#[test]
fn an_eval_stop_needs_until_solved_and_a_rule_it_knows() {
    let out = tmp("eval-stop");
    let err = refused(&["train", "--algo", "a2c", "--steps", "100", "--eval-stop", "likely"], &out);
    assert!(err.contains("--until-solved"), "{err}");
    let err = refused(&[&RACING[..], &["--eval-stop", "maybe"]].concat(), &out);
    assert!(err.contains("--eval-stop") && err.contains("maybe") && err.contains("likely"), "{err}");
    assert!(!out.exists(), "a refused run writes nothing");
    // The rule is part of the run: its checkpoint keeps it for --resume.
    let args = ["train", "--algo", "a2c", "--envs", "2", "--steps", "200", "--eval-every", "60", "--until-solved"];
    let o = wl(&[&args[..], &["--eval-stop", "likely", "--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("checkpoint.json")).unwrap();
    assert!(text.contains("\"eval_stop\":\"likely\""), "the checkpoint records the rule");
    // And run.json says how the run evaluates and stops, beside its config.
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let o = &run["options"];
    assert_eq!(
        (o["eval_stop"].as_str(), o["until_solved"].as_bool(), o["eval_every"].as_u64()),
        (Some("likely"), Some(true), Some(60)),
        "{run}"
    );
}

#[test]
fn a_stop_streak_needs_until_solved_is_refused_out_of_range_naming_the_value_and_is_kept() {
    let out = tmp("streak");
    let err = refused(&["train", "--algo", "a2c", "--steps", "100", "--stop-streak", "2"], &out);
    assert!(err.contains("--until-solved"), "{err}");
    for bad in ["0", "21", "-1", "two", "1.5"] {
        let flag = format!("--stop-streak={bad}");
        let err = refused(&[&RACING[..], &[flag.as_str()]].concat(), &out);
        assert!(err.contains("--stop-streak") && err.contains(bad), "{bad}: {err}");
    }
    assert!(!out.exists(), "a refused run writes nothing");
    // The streak is part of the run: its checkpoint and run.json keep it; a run with the default
    // writes neither (so checkpoints of runs before the flag still resume).
    let args = ["train", "--algo", "a2c", "--envs", "2", "--steps", "200", "--eval-every", "60", "--until-solved"];
    let o = wl(&[&args[..], &["--stop-streak", "3", "--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("checkpoint.json")).unwrap();
    assert!(text.contains("\"stop_streak\":3"), "the checkpoint records the streak");
    let run: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    assert_eq!(run["options"]["stop_streak"].as_u64(), Some(3), "{run}");
    let s = summary(&out);
    assert!(s.get("stopped_solved").is_none() && s.get("streak_met_wall_seconds").is_none(), "{s}");
    let _ = std::fs::remove_dir_all(&out);
    let o = wl(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = std::fs::read_to_string(out.join("run.json")).unwrap();
    assert!(!run.contains("stop_streak"), "{run}");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn a_run_that_never_solves_trains_its_whole_budget() {
    let out = tmp("budget");
    let args = ["train", "--algo", "a2c", "--envs", "2", "--steps", "2000", "--eval-every", "60", "--until-solved"];
    let o = wl(&[&args[..], &["--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert!(s["env_steps"].as_u64().unwrap() >= 2000, "{}", s["env_steps"]);
    assert!(s.get("stopped_solved").is_none() && s["first_eval_300_wall_seconds"].is_null(), "{s}");
    assert_eq!(s["evaluations"].as_array().unwrap().len(), 2, "iterations 60 and 120 of 125");
    // An untrained policy cannot solve: each evaluation stopped at the end of a block, long
    // before its 100 episodes; the held-out one at the end played them all.
    for e in s["evaluations"].as_array().unwrap() {
        let n = e["stopped_after"].as_u64().unwrap_or_else(|| panic!("an untrained policy's evaluation stops: {e}"));
        assert!(n % 10 == 0 && n <= 40, "{e}");
    }
    assert_eq!(s["eval"]["episodes"], 100, "{s}");
    assert!(s["test_eval_seconds"].as_f64().unwrap() > 0.0, "the held-out evaluation is timed apart");
    let _ = std::fs::remove_dir_all(out);
}

/// A few minutes: tuned A2C until a periodic evaluation solves, on seed 262 (a fresh seed of
/// `docs/solve/README.md`, *A cost on a hip at its limit*; 1,536,000 env steps at this cadence),
/// then the same run with a stop margin and with `--eval-stop likely`.
/// Seed 101, the shipped walker's, solved with the preset before its hip cost and does not with it.
#[test]
#[ignore]
fn tuned_a2c_stops_at_its_first_solving_evaluation() {
    let out = tmp("solve");
    let args =
        ["train", "--algo", "a2c", "--preset", "tuned", "--seed", "262", "--eval-every", "800", "--until-solved"];
    let o = wl(&[&args[..], &["--test-first-seed", "2000000", "--out", out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["stopped_solved"], true, "{s}");
    let steps = s["env_steps"].as_u64().unwrap();
    assert!(steps < 5_000_000, "stopped before the 5M-step budget: {steps}");
    let (wall, train) =
        (s["first_eval_300_wall_seconds"].as_f64().unwrap(), s["first_eval_300_seconds"].as_f64().unwrap());
    assert!(
        wall >= train + s["evaluations"].as_array().unwrap().last().unwrap()["eval_seconds"].as_f64().unwrap() - 1e-6
    );
    assert!(s["best"]["eval"]["episodes"] == 100, "the solving policy is scored on the test seeds");
    println!("{}", String::from_utf8_lossy(&o.stdout));
    // With a margin of 3 points the same run (the same bits up to there) stops at the first
    // evaluation of at least 303, no sooner, and says when.
    let first = s["evaluations"].as_array().unwrap().last().unwrap()["mean"].as_f64().unwrap();
    // The same run again with `extra` flags, into its own directory: that directory and its summary.
    let again = |extra: &[&str], name: &str| {
        let dir = tmp(name);
        let out = [extra, &["--test-first-seed", "2000000", "--out", dir.to_str().unwrap()]].concat();
        let o = wl(&[&args[..], &out[..]].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s = summary(&dir);
        (dir, s)
    };
    let (margin, m) = again(&["--stop-margin", "3"], "solve-margin");
    let evals = m["evaluations"].as_array().unwrap();
    let means: Vec<f64> = evals.iter().map(|e| e["mean"].as_f64().unwrap()).collect();
    assert!(means[..means.len() - 1].iter().all(|&x| x < 303.0), "{means:?}");
    if m["stopped_solved"] == true {
        assert!(*means.last().unwrap() >= 303.0 && m["margin_met_wall_seconds"].as_f64().is_some(), "{m}");
        assert!(m["env_steps"].as_u64().unwrap() >= steps, "not before the margin-free stop");
    }
    if first >= 303.0 {
        assert_eq!(m["env_steps"].as_u64().unwrap(), steps, "a stop with the margin to spare is the same stop");
    }
    let _ = std::fs::remove_dir_all(margin);
    // Under --eval-stop likely the evaluations before the stop play fewer episodes (or as many),
    // and, none of them having been about to solve, the run stops at the same step with the same
    // solving evaluation.
    let (likely, l) = again(&["--eval-stop", "likely"], "solve-likely");
    assert_eq!((l["stopped_solved"].clone(), l["env_steps"].as_u64().unwrap()), (true.into(), steps), "{l}");
    let played = |s: &serde_json::Value| -> Vec<u64> {
        s["evaluations"].as_array().unwrap().iter().map(|e| e["stopped_after"].as_u64().unwrap_or(100)).collect()
    };
    let (bound, quick) = (played(&s), played(&l));
    assert_eq!(bound.len(), quick.len());
    assert!(bound.iter().zip(&quick).all(|(b, q)| q <= b), "{bound:?} {quick:?}");
    assert_eq!(l["best"]["eval"]["mean"], s["best"]["eval"]["mean"], "the same solving policy");
    let _ = std::fs::remove_dir_all(likely);
    // With a streak of two the same run stops no sooner, only after two solving evaluations in
    // a row, and its policy is the second's.
    let (streak, k) = again(&["--stop-streak", "2"], "solve-streak");
    let evals = k["evaluations"].as_array().unwrap();
    assert!(k["env_steps"].as_u64().unwrap() >= steps, "not before the first solving evaluation");
    if k["stopped_solved"] == true {
        let last: Vec<f64> = evals[evals.len() - 2..].iter().map(|e| e["mean"].as_f64().unwrap()).collect();
        assert!(last.iter().all(|&m| m >= 300.0) && k["streak_met_wall_seconds"].as_f64().is_some(), "{k}");
        assert_eq!(k["best"]["at"]["iteration"], evals.last().unwrap()["iteration"], "the second's policy");
    }
    let _ = std::fs::remove_dir_all(streak);
    let _ = std::fs::remove_dir_all(out);
}
