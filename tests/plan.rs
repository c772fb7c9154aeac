//! Plans (issue 17 §1): `sweep --plan` and `report --plan` write a batch's runs as lines that
//! `run-job` runs one at a time, with the bits of the local batch; `run-job --status` says what is
//! finished; bad plans and indices are refused by line, field and value.

mod common;

use std::fs;
use std::path::Path;

use common::cli::{tmp, wl};

const TINY: [&str; 13] = [
    "sweep",
    "--algo",
    "ppo",
    "--preset",
    "paper",
    "--values",
    "0.9,0.95",
    "--seeds",
    "1",
    "--iterations",
    "2",
    "--eval-every",
    "1",
];

fn ok(args: &[&str]) -> String {
    let out = wl(args);
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{args:?} failed:\n{stdout}\n{stderr}");
    format!("{stdout}{stderr}")
}

fn refused(args: &[&str], needle: &str) {
    let out = wl(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(stderr.contains(needle), "{args:?}: expected {needle:?} in {stderr}");
}

fn read(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn run_job_runs_a_plan_line_to_the_bits_of_the_local_sweep() {
    let (local, planned) = (tmp("local"), tmp("planned"));
    let (l, p) = (local.to_str().unwrap(), planned.to_str().unwrap());
    let plan = planned.join("plan.jsonl");
    let plan_s = plan.to_str().unwrap();
    ok(&[&TINY[..], &["--eval-episodes", "2", "--out", l]].concat());
    let said = ok(&[&TINY[..], &["--eval-episodes", "2", "--out", p, "--plan", plan_s]].concat());
    assert!(said.contains("wrote a plan of 2 runs"), "{said}");
    assert!(!planned.join("runs").exists(), "--plan must not run anything");
    let lines: Vec<serde_json::Value> = read(&plan).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0]["out"], "runs/lambda=0.9/seed1", "out is relative to the plan's directory");
    assert_eq!((lines[1]["value"].as_f64(), lines[1]["seed"].as_u64()), (Some(0.95), Some(1)));

    let status = ok(&["run-job", plan_s, "--status"]);
    assert!(status.contains("2 runs: 0 finished, 0 checkpointed, 2 new"), "{status}");
    for i in ["0", "1"] {
        ok(&["run-job", plan_s, "--index", i]);
    }
    for run in ["runs/lambda=0.9/seed1", "runs/lambda=0.95/seed1"] {
        for file in ["policy.json", "best-policy.json"] {
            assert_eq!(read(&local.join(run).join(file)), read(&planned.join(run).join(file)), "{run}/{file}");
        }
    }
    let status = ok(&["run-job", plan_s, "--status", "--json"]);
    assert!(status.contains(r#""finished":2"#), "{status}");
    // A finished run is not run again, by run-job or by the sweep that renders from them.
    let again = ok(&["run-job", plan_s, "--index", "1"]);
    assert!(again.contains("(already done)"), "{again}");
    let render = ok(&[&TINY[..], &["--eval-episodes", "2", "--out", p]].concat());
    assert_eq!(render.matches("(already done)").count(), 2, "{render}");
    assert!(planned.join("sweep.svg").exists());

    // A plan moves with its runs: copied elsewhere, or re-rooted with --out-root.
    let moved = tmp("moved");
    fs::create_dir_all(&moved).unwrap();
    fs::copy(&plan, moved.join("plan.jsonl")).unwrap();
    let moved_plan = moved.join("plan.jsonl");
    let root = tmp("root");
    ok(&[
        "run-job",
        moved_plan.to_str().unwrap(),
        "--index",
        "0",
        "--out-root",
        root.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    let run = "runs/lambda=0.9/seed1/policy.json";
    assert_eq!(read(&root.join(run)), read(&local.join(run)), "two threads give the bits of one");
    assert!(!moved.join("runs").exists());
    for d in [local, planned, moved, root] {
        let _ = fs::remove_dir_all(d);
    }
}

#[test]
fn bad_plans_and_indices_are_refused_naming_the_line_and_the_value() {
    let dir = tmp("bad");
    let plan = dir.join("plan.jsonl");
    let plan_s = plan.to_str().unwrap();
    ok(&[&TINY[..], &["--out", dir.to_str().unwrap(), "--plan", plan_s]].concat());
    refused(&["run-job", plan_s, "--index", "2"], "--index 2: the plan");
    refused(&["run-job", plan_s], "--index");
    let good = read(&plan);
    let first = good.lines().next().unwrap().to_string();
    let line: serde_json::Value = serde_json::from_str(&first).unwrap();
    // (the field to change, by its keys; its new value; what the refusal must say)
    let cases: [(&[&str], serde_json::Value, &str); 7] = [
        (&["config", "gamma"], serde_json::json!(7.0), "gamma"),
        (&["seed"], serde_json::json!("one"), "line 2: seed"),
        (&["version"], serde_json::json!(9), "version 9"),
        (&["bogus"], serde_json::json!(1), "bogus"),
        (&["budget"], serde_json::json!({"iterations": 0}), "budget is 0"),
        (&["checkpoint_seconds"], serde_json::json!(-1.0), "checkpoint_seconds -1"),
        (&["env", "physics", "substeps"], serde_json::json!(0), "substeps"),
    ];
    for (keys, value, needle) in cases {
        let mut spoilt = line.clone();
        let (last, path) = keys.split_last().unwrap();
        let target = path.iter().fold(&mut spoilt, |v, k| &mut v[*k]);
        target.as_object_mut().unwrap().insert(last.to_string(), value);
        fs::write(&plan, format!("{first}\n{spoilt}\n")).unwrap();
        refused(&["run-job", plan_s, "--index", "0"], needle);
    }
    fs::write(&plan, format!("{first}\n{first}\n")).unwrap();
    refused(&["run-job", plan_s, "--status"], "two runs write to runs/lambda=0.9/seed1");
    fs::write(&plan, "\n").unwrap();
    refused(&["run-job", plan_s, "--status"], "no runs in it");
    refused(&["run-job", dir.join("missing.jsonl").to_str().unwrap(), "--status"], "missing.jsonl");
    let _ = fs::remove_dir_all(dir);
}

#[test]
fn report_writes_its_plan_for_the_parts_asked() {
    let dir = tmp("report");
    let runs = dir.join("runs");
    let plan = runs.join("plan.jsonl");
    let said = ok(&[
        "report",
        "--quick",
        "--seeds",
        "1",
        "--only",
        "a2c",
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        dir.join("REPORT.md").to_str().unwrap(),
        "--plan",
        plan.to_str().unwrap(),
    ]);
    assert!(said.contains("wrote a plan of 6 runs"), "{said}");
    let text = read(&plan);
    assert!(text.lines().all(|l| l.contains(r#""out":"a2c-paper/lambda="#)), "{text}");
    assert!(!dir.join("REPORT.md").exists(), "--plan writes no report");
    let _ = fs::remove_dir_all(dir);
}
