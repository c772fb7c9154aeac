//! `eval` (deterministic evaluation of a policy file on unseen seeds), `act` (a policy's action
//! for given observations) and `config` (a preset's knobs as JSON).

use std::fs;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::AlgoConfig;
use walker_lab::env::bipedal_walker::OBS_DIM;
use walker_lab::env::episodes::{limit_shares, Summary};
use walker_lab::env::Observation;

use super::args::{parse_physics, RunArgs};
use super::parallel::evaluate_parallel;
use super::print::episode_line;
use super::run::solved;

#[derive(Args)]
pub struct EvalArgs {
    /// A policy file written by `train` (or the page).
    #[arg(long)]
    pub policy: PathBuf,
    /// Episodes, on seeds first-seed..first-seed+n.
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    pub episodes: u64,
    /// First evaluation seed (training never uses seeds below 2⁶³).
    #[arg(long, default_value_t = 0)]
    pub first_seed: u64,
    /// Evaluate on hardcore terrain whatever the policy was trained on.
    #[arg(long)]
    pub hardcore: bool,
    /// Physics settings as JSON, replacing those the policy was trained with (fields left out
    /// take the defaults), e.g. to ask how a gait fares under other physics.
    #[arg(long, value_name = "JSON")]
    pub physics: Option<String>,
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

pub fn eval(a: EvalArgs) -> Result<(), String> {
    let text = fs::read_to_string(&a.policy).map_err(|e| format!("{}: {e}", a.policy.display()))?;
    let file = PolicyFile::from_json(&text).map_err(|e| format!("{}: {e}", a.policy.display()))?;
    let policy = file.policy()?;
    // The policy's env without its training-time randomisation (`EnvConfig::nominal`).
    let mut env = file.env.nominal();
    env.hardcore |= a.hardcore;
    if let Some(text) = &a.physics {
        env.physics = parse_physics(text)?;
        env.validate()?;
    }
    let end = a.first_seed.checked_add(a.episodes).ok_or("--first-seed + --episodes overflows")?;
    let reports = evaluate_parallel(&policy, &env, a.first_seed..end, a.threads)?;
    let s = Summary::of(&reports);
    let solved = solved(&s);
    let limits = limit_shares(&reports);
    if a.json {
        for r in &reports {
            println!("{}", serde_json::to_string(r).expect("json"));
        }
        // `at_limit` in the form `summary.json`'s evaluations store it, with its joints named.
        println!(
            "{}",
            json!({ "summary": "eval", "policy": a.policy, "algo": file.algo, "hardcore": env.hardcore, "result": s,
                    "at_limit": limits, "joints": JOINTS, "solved": solved })
        );
    } else {
        for r in &reports {
            println!("{}", episode_line(r));
        }
        println!(
            "{} policy ({} steps trained), {} episodes{}: mean {:.1} ± {:.1}, median {:.1}, ≥ 300 {:.0}%, fell {:.0}% — {}",
            file.algo.name(),
            file.trained_steps,
            s.episodes,
            if env.hardcore { " on hardcore terrain" } else { "" },
            s.mean,
            s.std,
            s.median,
            100.0 * s.share_300,
            100.0 * s.share_fell,
            if solved { "solved" } else { "not solved (needs mean ≥ 300 over ≥ 100 episodes)" }
        );
        let shares: Vec<String> = JOINTS
            .iter()
            .zip(limits)
            .map(|(name, [lo, hi])| format!("{name} {:.0}% / {:.0}%", 100.0 * lo, 100.0 * hi))
            .collect();
        println!("steps at a joint limit (lower / upper): {}", shares.join(", "));
    }
    Ok(())
}

/// The joints in `EpisodeReport::limit_steps`' order (and `EvalPoint::at_limit`'s).
const JOINTS: [&str; 4] = ["hip 0", "knee 0", "hip 1", "knee 1"];

/// Prints a preset's full config as JSON (the fields `--set` accepts).
#[derive(Args)]
#[command(group(clap::ArgGroup::new("algorithm").required(true).args(["algo"])))]
pub struct ConfigArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Print the numeric knobs instead: name, range, and both presets' values.
    #[arg(long)]
    pub knobs: bool,
}

pub fn config(a: ConfigArgs) -> Result<(), String> {
    if a.knobs {
        println!("{}", serde_json::to_string_pretty(&AlgoConfig::knobs_json(a.run.algo())).expect("json"));
        return Ok(());
    }
    let c = a.run.config(None)?;
    println!("{}", serde_json::to_string_pretty(&c.to_json()).expect("json"));
    Ok(())
}

/// Reads observations from stdin, one JSON array of 24 numbers per line, and prints the
/// policy's deterministic action for each as a JSON array (for checking another reader of the
/// policy format against this one, e.g. `scripts/gymnasium_eval.py`).
#[derive(Args)]
pub struct ActArgs {
    /// A policy file written by `train` (or the page).
    #[arg(long)]
    pub policy: PathBuf,
}

pub fn act(a: ActArgs) -> Result<(), String> {
    use std::io::{BufRead, Write};
    let text = fs::read_to_string(&a.policy).map_err(|e| format!("{}: {e}", a.policy.display()))?;
    let policy =
        PolicyFile::from_json(&text).and_then(|f| f.policy()).map_err(|e| format!("{}: {e}", a.policy.display()))?;
    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    for (i, line) in std::io::stdin().lock().lines().enumerate() {
        let line = line.map_err(|e| format!("reading stdin: {e}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let obs: Vec<f32> =
            serde_json::from_str(&line).map_err(|e| format!("line {}: not a JSON list of numbers: {e}", i + 1))?;
        let obs: Observation = obs
            .as_slice()
            .try_into()
            .map_err(|_| format!("line {}: an observation has {OBS_DIM} numbers, got {}", i + 1, obs.len()))?;
        writeln!(out, "{}", serde_json::to_string(&policy.act(&obs)).expect("json")).map_err(|e| e.to_string())?;
    }
    out.flush().map_err(|e| e.to_string())
}
