#![cfg(not(target_arch = "wasm32"))]
//! Fresh seeds (issue 15 §3): `--seed random` draws a seed from the OS, prints it, and the run's
//! files record the number, so typing it back repeats the run bit for bit; a bad seed is
//! refused naming it; and the core (`src/env`, `src/nn`, `src/algo`) draws no OS entropy and
//! has no platform code (STYLE.md habit 8). The wasm side is the `newSeed()` test in tests/wasm.rs.

mod common;
use common::cli::{tmp, wl};
use std::path::{Path, PathBuf};
use std::process::Output;

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The seed a `--seed random` command printed on stderr: "seed: N (drawn from the OS; --seed N
/// repeats this run)".
fn printed_seed(o: &Output) -> u64 {
    let err = String::from_utf8_lossy(&o.stderr);
    let line = err.lines().find(|l| l.starts_with("seed: ")).unwrap_or_else(|| panic!("no seed line in {err:?}"));
    let seed: u64 = line["seed: ".len()..].split(' ').next().unwrap().parse().expect("a number");
    assert!(line.contains(&format!("--seed {seed} repeats this run")), "{line}");
    assert!(seed < 1 << 53, "{seed} is beyond what the page can type (2⁵³ − 1)");
    seed
}

/// A small A2C run into `out` with `--seed seed`: 3,400 steps of one env, so at least two
/// episodes end whatever the seed (an episode lasts at most 1,600 steps; with 1,000 steps a
/// drawn seed whose walker stood still ended none, and the comparison below had nothing to compare).
fn train(seed: &str, out: &Path) -> Output {
    let o = wl(&[
        "train",
        "--algo",
        "a2c",
        "--envs",
        "1",
        "--steps",
        "3400",
        "--eval-episodes",
        "2",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn seed_random_prints_a_fresh_seed_the_files_record_and_that_repeats_the_run() {
    let (a, b, again) = (tmp("random-a"), tmp("random-b"), tmp("random-again"));
    let seed_a = printed_seed(&train("random", &a));
    let seed_b = printed_seed(&train("random", &b));
    assert_ne!(seed_a, seed_b, "two draws gave the same seed");
    // Outputs record the number, never the word.
    for f in ["run.json", "summary.json", "policy.json", "checkpoint.json"] {
        let text = read(&a.join(f));
        assert!(!text.contains("random\""), "{f} records the word random");
    }
    let run: serde_json::Value = serde_json::from_str(&read(&a.join("run.json"))).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&read(&a.join("summary.json"))).unwrap();
    assert_eq!(run["seed"], seed_a);
    assert_eq!(summary["seed"], seed_a);
    // The printed seed, typed back, is the same run: episodes, the final policy, the run.
    let o = train(&seed_a.to_string(), &again);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("drawn from the OS"), "a given seed is not drawn");
    let episodes = read(&a.join("episodes.csv"));
    assert!(episodes.lines().count() > 2, "too few episodes to compare: {episodes}");
    assert_eq!(read(&again.join("episodes.csv")), episodes);
    assert_eq!(read(&again.join("policy.json")), read(&a.join("policy.json")));
    assert_eq!(read(&again.join("run.json")), read(&a.join("run.json")));
    assert_ne!(read(&b.join("episodes.csv")), episodes, "another seed, the same episodes");
    for d in [a, b, again] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn heuristic_seed_random_plays_a_fresh_block_of_seeds_from_the_drawn_one() {
    let o = wl(&["heuristic", "--seed", "random", "--episodes", "2", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first = printed_seed(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<serde_json::Value> = stdout.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines[0]["seed"], first);
    assert_eq!(lines[1]["seed"], first + 1);
    // The same block again, given.
    let again = wl(&["heuristic", "--seed", &first.to_string(), "--episodes", "2", "--json"]);
    assert_eq!(String::from_utf8_lossy(&again.stdout), stdout);
}

#[test]
fn a_bad_seed_is_refused_naming_it_and_a_refused_command_draws_none() {
    for cmd in
        [&["train", "--algo", "a2c", "--out", "/nonexistent/never-written"][..], &["heuristic"], &["tune-heuristic"]]
    {
        for bad in ["banana", "-1", "1.5", "18446744073709551616", ""] {
            let args: Vec<&str> = cmd.iter().copied().chain(["--seed", bad]).collect();
            let o = wl(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!o.status.success(), "{args:?} should fail");
            assert!(err.contains(&format!("'{bad}'")) && err.contains("random"), "{args:?}: {err:?}");
        }
    }
    // A flag refused after parsing: no seed is drawn or printed, nothing is written.
    let out = tmp("refused");
    let o = wl(&["train", "--algo", "ppo", "--lambda", "1.5", "--seed", "random", "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("lambda"), "{err}");
    assert!(!err.contains("seed: "), "a refused run drew a seed: {err}");
    assert!(!out.exists());
}

#[test]
fn every_seed_flag_says_random_is_accepted() {
    for cmd in ["train", "heuristic", "tune-heuristic"] {
        let o = wl(&[cmd, "--help"]);
        let help = String::from_utf8_lossy(&o.stdout);
        let seed = help.split("--seed <SEED>").nth(1).unwrap_or_else(|| panic!("{cmd} --help has no --seed"));
        let doc = seed.split("\n      --").next().unwrap();
        assert!(doc.contains("`random`"), "{cmd} --help: {doc}");
    }
}

/// Every `.rs` file under `dir`, with its text.
fn sources(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push((path.clone(), read(&path)));
        }
    }
    out
}

#[test]
fn the_core_draws_no_os_entropy_and_has_no_platform_code() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for core in ["src/env", "src/nn", "src/algo"] {
        let files = sources(&root.join(core));
        assert!(!files.is_empty(), "{core} has no sources");
        for (path, text) in files {
            for banned in ["getrandom", "cfg(target_arch", "wasm_bindgen", "wgpu"] {
                assert!(!text.contains(banned), "{} mentions {banned}: the core stays platform-free", path.display());
            }
        }
    }
}
