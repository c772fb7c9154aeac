//! The page's copy of the study (`www/study.json`) is what `wl study-data` writes from the
//! committed report runs — regenerate it with `walker-lab study-data` when the runs change.

use std::process::Command;

fn wl(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_walker-lab")).args(args).output().expect("the CLI runs")
}

#[test]
fn the_committed_study_data_is_what_the_report_runs_give() {
    let out = std::env::temp_dir().join(format!("walker-lab-study-{}.json", std::process::id()));
    let o = wl(&["study-data", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fresh = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    let committed = std::fs::read_to_string("www/study.json").expect("www/study.json is committed");
    assert!(fresh == committed, "www/study.json is stale: run `walker-lab study-data` and commit it");
    let v: serde_json::Value = serde_json::from_str(&committed).unwrap();
    // The λ sweeps of both actor-critics, every value of the study, 3 seeds each.
    for algo in ["a2c", "ppo"] {
        let finals: Vec<_> =
            v["finals"].as_array().unwrap().iter().filter(|f| f["algo"] == algo && f["preset"] == "paper").collect();
        assert_eq!(finals.len(), walker_lab::algo::STUDY_LAMBDAS.len(), "{algo}");
        assert!(finals.iter().all(|f| f["seeds"] == 3 && f["eval_means"].as_array().unwrap().len() == 3));
    }
}

#[test]
fn study_data_without_runs_says_where_it_looked() {
    let o = wl(&["study-data", "--runs", "/nonexistent/runs", "--out", "/tmp/never-written.json"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("/nonexistent/runs: no finished runs"), "{err}");
}
