#![cfg(not(target_arch = "wasm32"))]
//! Checkpoints through the command line (issue 14): a run killed with SIGKILL part-way, or
//! stopped with Ctrl-C, and resumed ends with the same episodes, policies, evaluations and
//! metrics as the same run never stopped; a sweep killed part-way and run again continues its
//! half-finished run; a damaged checkpoint or output file is refused naming it.

mod common;
use common::cli::{tmp, wl};
use std::ffi::OsStr;
use std::fs;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn wl_ok<S: AsRef<OsStr>>(args: &[S]) -> String {
    let o = wl(args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn spawn<S: AsRef<OsStr>>(args: &[S]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_walker-lab"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starts")
}

/// A small PPO run: 256 env steps per iteration, periodic evaluations (so the best policy and
/// the evaluations list are part of what must survive), a checkpoint every iteration.
const ITERATIONS: u64 = 40;

/// `command`'s arguments for the small run: its settings, then `extra`, then `--out out`.
fn small_run(command: &str, extra: &[&str], out: &Path) -> Vec<String> {
    let set = r#"{"num_envs":4,"rollout_steps":64,"minibatch_size":64,"epochs":2}"#;
    let its = ITERATIONS.to_string();
    let common = ["--algo", "ppo", "--preset", "tuned", "--set", set, "--iterations", &its, "--eval-episodes", "2"];
    let tail = ["--checkpoint-every", "1", "--out", out.to_str().unwrap()];
    std::iter::once(command).chain(common).chain(extra.iter().copied()).chain(tail).map(String::from).collect()
}

fn train_args(out: &Path) -> Vec<String> {
    small_run("train", &["--eval-every", "5"], out)
}

/// The iteration a run's current checkpoint holds (none while there is none).
fn checkpoint_iteration(dir: &Path) -> Option<u64> {
    let text = fs::read_to_string(dir.join("checkpoint.json")).ok()?;
    serde_json::from_str::<Value>(&text).ok()?["iteration"].as_u64()
}

/// Waits until the run's checkpoint is at iteration `at` or later, failing if the run ends
/// first (then it was too short to be stopped part-way, and the test would prove nothing).
fn wait_for_checkpoint(child: &mut Child, dir: &Path, at: u64) -> u64 {
    let start = Instant::now();
    loop {
        if let Some(it) = checkpoint_iteration(dir).filter(|&it| it >= at) {
            return it;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before its checkpoint reached iteration {at}");
        }
        assert!(start.elapsed() < Duration::from_secs(300), "no checkpoint at iteration {at} after 5 minutes");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Starts `args`, and kills it (SIGKILL) once the checkpoint in `dir` has reached iteration 8.
fn kill_part_way(args: &[String], dir: &Path) {
    let mut child = spawn(args);
    wait_for_checkpoint(&mut child, dir, 8);
    child.kill().unwrap();
    child.wait().unwrap();
}

/// `value` without the fields that time the run (they differ between any two runs).
fn untimed(mut value: Value) -> Value {
    const TIMED: [&str; 9] = [
        "train_seconds",
        "env_steps_per_second",
        "eval_seconds",
        "test_eval_seconds",
        "first_eval_300_seconds",
        "first_eval_300_wall_seconds",
        "sps",
        "wall_time",
        "timings",
    ];
    fn strip(v: &mut Value) {
        match v {
            Value::Object(m) => {
                for k in TIMED {
                    m.remove(k);
                }
                m.values_mut().for_each(strip);
            }
            Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    strip(&mut value);
    value
}

fn json_file(path: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).unwrap()
}

fn metrics(dir: &Path) -> Vec<Value> {
    fs::read_to_string(dir.join("metrics.jsonl"))
        .unwrap()
        .lines()
        .map(|l| untimed(serde_json::from_str(l).unwrap()))
        .collect()
}

/// Everything two runs' directories must agree on, bit for bit (timings aside).
fn assert_same_run(a: &Path, b: &Path) {
    // rewards.svg too: a resumed run rebuilds its curve from the episodes in its checkpoint.
    for file in ["episodes.csv", "policy.json", "best-policy.json", "rewards.svg"] {
        let (x, y) = (fs::read(a.join(file)).unwrap(), fs::read(b.join(file)).unwrap());
        assert!(x == y, "{file} differs between {} and {}", a.display(), b.display());
    }
    assert_eq!(untimed(json_file(&a.join("summary.json"))), untimed(json_file(&b.join("summary.json"))));
    let (ma, mb) = (metrics(a), metrics(b));
    assert_eq!(ma.len() as u64, ITERATIONS);
    assert!(ma == mb, "metrics.jsonl differs");
}

fn resume(dir: &Path) -> String {
    wl_ok(&["train", "--resume", dir.to_str().unwrap()])
}

/// The iteration a resume says it continued from.
fn resumed_at(stderr: &str) -> u64 {
    let at =
        stderr.split(" at iteration ").nth(1).unwrap_or_else(|| panic!("no 'resuming … at iteration' in {stderr}"));
    at.split(' ').next().unwrap().parse().unwrap()
}

#[test]
fn a_killed_or_interrupted_run_resumes_to_the_same_bits_as_one_never_stopped() {
    let straight = tmp("straight");
    wl_ok(&train_args(&straight));

    // SIGKILL part-way (possibly during a checkpoint's write), then resume.
    let killed = tmp("killed");
    let args = train_args(&killed);
    kill_part_way(&args, &killed);
    assert!(!killed.join("summary.json").exists(), "killed before the end");
    // Starting it afresh would throw its progress away: refused, pointing at --resume.
    let o = wl(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--resume"), "{err}");
    let at = resumed_at(&resume(&killed));
    assert!((8..ITERATIONS).contains(&at), "resumed at iteration {at}");
    assert_same_run(&straight, &killed);

    // Ctrl-C: the run checkpoints, says so and exits 130; resuming ends as the others.
    let stopped = tmp("stopped");
    let mut child = spawn(&train_args(&stopped));
    wait_for_checkpoint(&mut child, &stopped, 8);
    let pid = child.id().to_string();
    assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at iteration ") && err.contains("checkpoint.json"), "{err}");
    let at = resumed_at(&resume(&stopped));
    assert!((8..ITERATIONS).contains(&at), "resumed at iteration {at}");
    assert_same_run(&straight, &stopped);

    // A finished run's checkpoint resumes to the same end again (nothing left to train).
    resume(&straight);
    assert_same_run(&straight, &stopped);
    for d in [straight, killed, stopped] {
        let _ = fs::remove_dir_all(d);
    }
}

#[test]
fn a_damaged_checkpoint_or_output_file_is_refused_naming_it() {
    let dir = tmp("damaged");
    let mut args = train_args(&dir);
    let i = args.iter().position(|a| a == "--iterations").unwrap();
    args[i + 1] = "3".into();
    wl_ok(&args);
    let refused = |needle: &str| {
        let o = wl(&["train", "--resume", dir.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "a damaged run must not resume");
        assert!(err.contains(needle), "stderr {err:?} does not mention {needle:?}");
    };
    let checkpoint = dir.join("checkpoint.json");
    let good = fs::read_to_string(&checkpoint).unwrap();
    fs::write(&checkpoint, &good[..good.len() / 2]).unwrap();
    refused("truncated?");
    fs::write(&checkpoint, good.replacen("\"seed\":1", "\"seed\":2", 1)).unwrap();
    refused("checksum");
    fs::write(&checkpoint, &good).unwrap();
    let episodes = dir.join("episodes.csv");
    let text = fs::read_to_string(&episodes).unwrap();
    fs::write(&episodes, &text[..text.len() - 10]).unwrap();
    refused("episodes.csv");
    fs::remove_file(&checkpoint).unwrap();
    refused("checkpoint.json");
    // Flags that clash with a resume, or a train without either, are refused by name.
    let d = dir.to_str().unwrap();
    for (args, needle) in [
        (vec!["train", "--resume", d, "--algo", "ppo"], "--algo"),
        (vec!["train", "--resume", d, "--lambda", "0.5"], "--lambda"),
        (vec!["train", "--out", d], "--algo"),
        (vec!["train", "--algo", "ppo", "--checkpoint-seconds", "-1", "--out", d], "--checkpoint-seconds -1"),
    ] {
        let o = wl(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(needle), "{args:?}: {err}");
    }
    let _ = fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_killed_part_way_continues_its_half_finished_run() {
    let sweep = |out: &Path| {
        small_run("sweep", &["--values", "0.9", "--seeds", "1", "--eval-every", "10", "--threads", "1"], out)
    };
    let straight = tmp("sweep-straight");
    wl_ok(&sweep(&straight));

    let killed = tmp("sweep-killed");
    let args = sweep(&killed);
    let run = killed.join("runs/lambda=0.9/seed1");
    kill_part_way(&args, &run);
    let err = wl_ok(&args);
    assert!(err.contains("resuming from its checkpoint at iteration "), "{err}");
    // The finished run leaves its result, not its checkpoint.
    assert!(!run.join("checkpoint.json").exists());
    let result = |d: &Path| untimed(json_file(&d.join("runs/lambda=0.9/seed1/result.json")));
    assert_eq!(result(&straight), result(&killed));
    for d in [straight, killed] {
        let _ = fs::remove_dir_all(d);
    }
}
