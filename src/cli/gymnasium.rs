//! Scores in Gymnasium's own Box2D BipedalWalker-v3, through `scripts/gymnasium_eval.py` in the
//! venv that `scripts/gymnasium.sh` makes (`target/gymnasium-venv`, relative to the working
//! directory, as the report's other default paths are). Never makes the venv itself: without
//! it, callers skip the Gymnasium figures and say so. A score is cached beside the policy file
//! it was taken from, keyed by that file's checksum, so a resumed report does not replay it.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};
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

/// The policy at `policy` scored on Gymnasium's seeds first_seed..first_seed + episodes, from
/// `cache` if it holds that score of this very file.
pub fn score(policy: &Path, first_seed: u64, episodes: u64, hardcore: bool, cache: &Path) -> Result<GymScore, String> {
    let text = std::fs::read(policy).map_err(|e| format!("{}: {e}", policy.display()))?;
    let key = Fnv1a::hex_of(&text);
    let fresh = |c: &Cached| {
        c.policy == key
            && c.episodes == episodes
            && c.first_seed == first_seed
            && c.hardcore == hardcore
            && c.result.mean_length.is_some()
    };
    if let Some(c) = std::fs::read_to_string(cache).ok().and_then(|t| serde_json::from_str::<Cached>(&t).ok()) {
        if fresh(&c) {
            return Ok(c.result);
        }
    }
    let mut cmd = Command::new(PYTHON);
    cmd.arg(SCRIPT).arg("--policy").arg(policy).args([
        "--episodes",
        &episodes.to_string(),
        "--first-seed",
        &first_seed.to_string(),
        "--json",
    ]);
    if hardcore {
        cmd.arg("--hardcore");
    }
    let out = cmd.output().map_err(|e| format!("{PYTHON} {SCRIPT}: {e}"))?;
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
    let cached = Cached { policy: key, episodes, first_seed, hardcore, env, result: result.clone() };
    std::fs::write(cache, serde_json::to_string_pretty(&cached).expect("json"))
        .map_err(|e| format!("{}: {e}", cache.display()))?;
    Ok(result)
}

/// Where a run directory's best policy and its cached Gymnasium score are.
pub fn best_policy_paths(run_dir: &Path) -> (PathBuf, PathBuf) {
    (run_dir.join("best-policy.json"), run_dir.join("gymnasium.json"))
}
