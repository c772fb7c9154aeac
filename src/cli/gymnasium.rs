//! Scores in Gymnasium's own Box2D BipedalWalker-v3, through `scripts/gymnasium_eval.py` in the
//! venv that `scripts/gymnasium.sh` makes (`target/gymnasium-venv`, relative to the working
//! directory, as the report's other default paths are). Never makes the venv itself: without
//! it, callers skip the Gymnasium figures and say so. A score is cached beside the policy file
//! it was taken from, keyed by that file's checksum, so a resumed report does not replay it.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};
use walker_lab::algo::{EvalStop, Tally, EVAL_BLOCK};
use walker_lab::hash::Fnv1a;

const PYTHON: &str = "target/gymnasium-venv/bin/python";
const SCRIPT: &str = "scripts/gymnasium_eval.py";

/// What `scripts/gymnasium_eval.py --json` measured.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GymScore {
    pub episodes: u64,
    pub mean: f64,
    pub std: f64,
    pub share_300: f64,
    pub share_fell: f64,
    /// Mean episode length (1600 for a gait that never finishes nor falls); absent in scores
    /// cached before it was kept, which are then taken again.
    #[serde(default)]
    pub mean_length: Option<f64>,
}

/// The cache file: the score and what it was taken of.
#[derive(Serialize, Deserialize)]
struct Cached {
    /// FNV-1a of the policy file's text.
    policy: String,
    episodes: u64,
    #[serde(default)]
    first_seed: u64,
    hardcore: bool,
    env: String,
    /// Each episode played in an env made for it (`scripts/gymnasium_eval.py` since 2026-12-23):
    /// scores cached before, from one env reset between episodes, are taken again.
    #[serde(default)]
    env_per_episode: bool,
    result: GymScore,
}

/// Why the Gymnasium figures cannot be taken here, if they cannot.
pub fn unavailable() -> Option<String> {
    if !Path::new(PYTHON).exists() || !Path::new(SCRIPT).exists() {
        return Some(format!(
            "no Gymnasium venv at {PYTHON} (or no {SCRIPT} here): run `bash scripts/gymnasium.sh -c ''` from the \
             repository's root to make it"
        ));
    }
    None
}

/// The score of the policy at `policy` on Gymnasium's seeds first_seed..first_seed + episodes
/// that `cache` holds, if it holds one of this very file taken that way. Needs no venv: a report
/// renders from committed scores on a machine without Python.
pub fn cached(
    policy: &Path,
    first_seed: u64,
    episodes: u64,
    hardcore: bool,
    cache: &Path,
) -> Result<Option<GymScore>, String> {
    lookup(policy, first_seed, episodes, hardcore, cache).map(|(_, score)| score)
}

/// The policy file's checksum (the cache's key) and [`cached`]'s answer, from one read of it.
fn lookup(
    policy: &Path,
    first_seed: u64,
    episodes: u64,
    hardcore: bool,
    cache: &Path,
) -> Result<(String, Option<GymScore>), String> {
    let text = std::fs::read(policy).map_err(|e| format!("{}: {e}", policy.display()))?;
    let key = Fnv1a::hex_of(&text);
    let fresh = |c: &Cached| {
        c.policy == key
            && c.episodes == episodes
            && c.first_seed == first_seed
            && c.hardcore == hardcore
            && c.result.mean_length.is_some()
            && c.env_per_episode
    };
    let c = std::fs::read_to_string(cache).ok().and_then(|t| serde_json::from_str::<Cached>(&t).ok());
    let score = c.filter(fresh).map(|c| c.result);
    Ok((key, score))
}

/// The policy at `policy` scored on Gymnasium's seeds first_seed..first_seed + episodes, from
/// `cache` if it holds that score of this very file ([`cached`]); else played in the venv's
/// Gymnasium and written to `cache`.
pub fn score(policy: &Path, first_seed: u64, episodes: u64, hardcore: bool, cache: &Path) -> Result<GymScore, String> {
    let (key, cached) = lookup(policy, first_seed, episodes, hardcore, cache)?;
    if let Some(s) = cached {
        return Ok(s);
    }
    let out =
        command(policy, first_seed, episodes, hardcore, 1).output().map_err(|e| format!("{PYTHON} {SCRIPT}: {e}"))?;
    if !out.status.success() {
        return Err(format!("{SCRIPT} on {}: {}", policy.display(), String::from_utf8_lossy(&out.stderr).trim()));
    }
    let last: serde_json::Value = String::from_utf8_lossy(&out.stdout)
        .lines()
        .last()
        .and_then(|l| serde_json::from_str(l).ok())
        .ok_or_else(|| format!("{SCRIPT} on {}: no summary line", policy.display()))?;
    let result: GymScore = serde_json::from_value(last["result"].clone()).map_err(|e| format!("{SCRIPT}: {e}"))?;
    let env = last["env"].as_str().unwrap_or("gymnasium").to_string();
    let cached =
        Cached { policy: key, episodes, first_seed, hardcore, env, env_per_episode: true, result: result.clone() };
    std::fs::write(cache, serde_json::to_string_pretty(&cached).expect("json"))
        .map_err(|e| format!("{}: {e}", cache.display()))?;
    Ok(result)
}

/// Where a run directory's best policy and its cached Gymnasium score are.
pub fn best_policy_paths(run_dir: &Path) -> (PathBuf, PathBuf) {
    (run_dir.join("best-policy.json"), run_dir.join("gymnasium.json"))
}

/// One check of a policy in Gymnasium's env during training (`train --solved-in both`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct GymCheck {
    /// The policy file checked, in the run's directory.
    pub policy: String,
    /// The periodic evaluation it followed.
    pub iteration: u64,
    pub global_step: u64,
    /// Episodes played: all it was asked for, unless it stopped once it could not solve.
    pub episodes: u64,
    /// Over the episodes played.
    pub mean: f64,
    pub share_fell: f64,
    pub solved: bool,
    /// Seconds this check took, and the run's wall-clock at its end.
    pub seconds: f64,
    pub wall_seconds: f64,
}

/// The policy at `policy` played in Gymnasium's env on seeds first_seed..first_seed + episodes
/// over `workers` processes, read episode by episode as they finish in seed order, and stopped
/// after the first block of [`EVAL_BLOCK`] episodes after which it gives up by `rule` (the rule
/// of `algo::evaluate_in_blocks`, applied here to Box2D's returns). Returns the episodes played, the
/// mean return over them and the share that fell. Never cached: a check is part of the run.
pub fn check(
    policy: &Path,
    first_seed: u64,
    episodes: u64,
    hardcore: bool,
    workers: usize,
    rule: EvalStop,
) -> Result<(u64, f64, f64), String> {
    read_check(command(policy, first_seed, episodes, hardcore, workers), episodes, rule, &policy.display().to_string())
}

/// `scripts/gymnasium_eval.py --json` on the policy at `policy`, seeds first_seed.., over
/// `workers` processes.
fn command(policy: &Path, first_seed: u64, episodes: u64, hardcore: bool, workers: usize) -> Command {
    let mut cmd = Command::new(PYTHON);
    cmd.arg(SCRIPT).arg("--policy").arg(policy).args([
        "--episodes",
        &episodes.to_string(),
        "--first-seed",
        &first_seed.to_string(),
        "--workers",
        &workers.max(1).to_string(),
        "--json",
    ]);
    if hardcore {
        cmd.arg("--hardcore");
    }
    cmd
}

fn kill_group(child: &mut std::process::Child) {
    #[cfg(unix)]
    if let Ok(pid) = libc::pid_t::try_from(child.id()) {
        // SAFETY: kill(2) on the group this child leads (its pid, spawned with process_group(0)).
        unsafe { libc::kill(-pid, libc::SIGKILL) };
    }
    let _ = child.kill();
}

/// [`check`]'s reading of the episode lines `cmd` prints, and its stop.
fn read_check(mut cmd: Command, episodes: u64, rule: EvalStop, policy: &str) -> Result<(u64, f64, f64), String> {
    use std::io::{BufRead, BufReader, Read};
    use std::process::Stdio;
    // Its own process group, so a stop ends the script's worker processes with it.
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let mut child =
        cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().map_err(|e| format!("{PYTHON} {SCRIPT}: {e}"))?;
    let stdout = child.stdout.take().expect("piped");
    let (mut tally, mut fell, mut stopped) = (Tally::default(), 0u64, false);
    for line in BufReader::new(stdout).lines() {
        let v = match line
            .map_err(|e| e.to_string())
            .and_then(|l| serde_json::from_str::<serde_json::Value>(&l).map_err(|e| format!("{e} in {l:?}")))
        {
            Ok(v) => v,
            Err(e) => {
                kill_group(&mut child);
                let _ = child.wait();
                return Err(format!("{SCRIPT} on {policy}: {e}"));
            }
        };
        let Some(ret) = v.get("return").and_then(serde_json::Value::as_f64) else {
            continue; // the summary line
        };
        tally.add(ret);
        fell += u64::from(v.get("fell").and_then(serde_json::Value::as_bool).unwrap_or(false));
        let played = tally.n as u64;
        if played % EVAL_BLOCK == 0 && played < episodes && rule.gives_up(&tally, episodes as usize).is_some() {
            stopped = true;
            kill_group(&mut child);
            break;
        }
    }
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    let status = child.wait().map_err(|e| format!("{SCRIPT}: {e}"))?;
    let played = tally.n as u64;
    if !stopped && (!status.success() || played != episodes) {
        return Err(format!("{SCRIPT} on {policy} ({status}, {played} of {episodes} episodes): {}", err.trim()));
    }
    let n = played.max(1) as f64;
    Ok((played, tally.sum / n, fell as f64 / n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    /// A stand-in for the script: prints `lines`, then runs the shell command `then`.
    fn fake(lines: &str, then: &str) -> Command {
        let mut c = Command::new("sh");
        c.arg("-c").arg(format!("printf '{lines}'; {then}"));
        c
    }

    fn episodes(n: usize, ret: f64, fell: bool) -> String {
        format!("{{\"seed\": 0, \"return\": {ret}, \"fell\": {fell}}}\\n").repeat(n)
    }

    #[test]
    fn a_check_that_cannot_solve_stops_at_the_end_of_its_block_without_waiting_for_the_rest() {
        // After 20 falls of -100, even 378.4 on each of the other 80 gives less than 300.
        let t = Instant::now();
        let (played, mean, fell) =
            read_check(fake(&episodes(40, -100.0, true), "sleep 30"), 100, EvalStop::Bound, "p").unwrap();
        assert_eq!((played, mean, fell), (20, -100.0, 1.0));
        assert!(t.elapsed() < Duration::from_secs(20), "the script was stopped, not waited for");
        // After 10 falls it still could: it goes on to the end.
        let lines = episodes(10, -100.0, true) + &episodes(90, 378.0, false);
        let (played, mean, fell) = read_check(fake(&lines, "exit 0"), 100, EvalStop::Bound, "p").unwrap();
        assert_eq!((played, fell), (100, 0.1));
        assert!((mean - (10.0 * -100.0 + 90.0 * 378.0) / 100.0).abs() < 1e-9);
        assert!(walker_lab::algo::solved(played as usize, mean));
    }

    #[test]
    fn under_the_likely_rule_a_check_of_a_gait_short_of_300_stops_after_its_first_block() {
        // 280 and 300 in turn: the bound plays 90 episodes, the likely rule 10.
        let lines = (episodes(1, 280.0, false) + &episodes(1, 300.0, false)).repeat(50);
        let (played, mean, _) = read_check(fake(&lines, "exit 0"), 100, EvalStop::Likely, "p").unwrap();
        assert_eq!((played, mean), (10, 290.0));
        let (played, _, _) = read_check(fake(&lines, "exit 0"), 100, EvalStop::Bound, "p").unwrap();
        assert_eq!(played, 90);
    }

    #[test]
    fn a_script_that_fails_or_stops_short_is_an_error_naming_it() {
        let e = read_check(
            fake(&episodes(3, 300.0, false), "echo 'no env here' >&2; exit 1"),
            100,
            EvalStop::Bound,
            "p.json",
        )
        .unwrap_err();
        assert!(e.contains("p.json") && e.contains("3 of 100 episodes") && e.contains("no env here"), "{e}");
        let e = read_check(fake(&episodes(99, 310.0, false), "exit 0"), 100, EvalStop::Bound, "p.json").unwrap_err();
        assert!(e.contains("99 of 100"), "{e}");
        let e = read_check(fake("not json\\n", "exit 0"), 100, EvalStop::Bound, "p.json").unwrap_err();
        assert!(e.contains("not json"), "{e}");
    }
}
