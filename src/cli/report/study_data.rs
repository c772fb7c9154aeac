//! `study-data`: the page's copy of what the full study found (`www/study.json`), written from
//! the report's stored runs — never copied by hand. For each experiment of the report (not the
//! fresh-seed re-runs, which repeat the tuned presets on other seeds) and each swept value:
//! - the reward curve as the page draws a run's: the mean of the last 100 training episodes,
//!   here per seed from the per-iteration means, then the mean and min–max band over seeds, on
//!   `GRID` iterations (the page's ghost curves);
//! - the final evaluation on held-out seeds, per seed, with the mean and a 95% interval (the
//!   page's "what the full study found" panel).
//!
//! `tests/study_data.rs` checks that the committed file is what this writes from the committed
//! runs.

use std::path::PathBuf;

use clap::Args;
use serde_json::{json, Value};
use walker_lab::algo::{Algo, SOLVED_EPISODES};

use super::{plan, ReportArgs};
use crate::cli::batch::{read_result, SweepRun};
use crate::cli::batch_outputs::{ci95_half_width, mean_sd};

/// Points per ghost curve: the page's chart is ~600 px wide.
const GRID: usize = 200;

#[derive(Args)]
pub struct StudyDataArgs {
    /// The report's stored runs.
    #[arg(long, default_value = "docs/report/runs")]
    pub runs: PathBuf,
    /// Where the page's data goes.
    #[arg(long, default_value = "www/study.json")]
    pub out: PathBuf,
}

pub fn study_data(a: StudyDataArgs) -> Result<(), String> {
    let args = ReportArgs {
        quick: false,
        seeds: 3,
        runs: a.runs.clone(),
        out: PathBuf::new(),
        threads: 1,
        only: None,
        plan: None,
    };
    let (mut curves, mut finals) = (Vec::new(), Vec::new());
    for (e, jobs) in plan(&args)? {
        if e.part.starts_with("fresh") {
            continue;
        }
        for &v in &e.values {
            let mut runs = Vec::new();
            for job in jobs.iter().filter(|j| j.value == v) {
                if let Some(run) = read_result(&job.dir)? {
                    runs.push(run);
                }
            }
            if runs.is_empty() {
                continue;
            }
            let key = json!({ "experiment": e.name, "algo": e.algo.name(), "preset": e.preset.name(),
                "hardcore": e.hardcore, "param": e.param, "value": v, "seeds": runs.len() });
            let mut curve = key.clone();
            curve["steps_per_iteration"] = steps_per_iteration(e.algo, &runs);
            curve["points"] = ghost(&runs);
            curves.push(curve);
            let evals: Vec<f64> = runs.iter().filter_map(|r| r.summary.eval.as_ref().map(|x| x.mean)).collect();
            let mut fin = key;
            fin["eval_means"] = json!(evals.iter().map(|&x| round1(x)).collect::<Vec<_>>());
            fin["mean"] = json!(round1(mean_sd(&evals).0));
            fin["ci95"] = finite(ci95_half_width(&evals));
            fin["eval_episodes"] = json!(runs[0].summary.eval.as_ref().map_or(0, |x| x.episodes));
            finals.push(fin);
        }
    }
    if curves.is_empty() {
        return Err(format!("{}: no finished runs of the report there (wl report writes them)", a.runs.display()));
    }
    let data = json!({
        "about": format!("written by `wl study-data` from {}: per experiment and value, the mean of the last {SOLVED_EPISODES} training episodes (per seed, from each iteration's mean), then the mean and min–max over seeds at {GRID} iterations; and each seed's final evaluation on held-out seeds", a.runs.display()),
        "window_episodes": SOLVED_EPISODES,
        "curves": curves,
        "finals": finals,
    });
    let text = serde_json::to_string(&data).expect("json") + "\n";
    std::fs::write(&a.out, &text).map_err(|e| format!("{}: {e}", a.out.display()))?;
    eprintln!(
        "wrote {} ({} curves, {} KB)",
        a.out.display(),
        data["curves"].as_array().map_or(0, Vec::len),
        text.len() / 1024
    );
    Ok(())
}

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(round1(x))
    } else {
        Value::Null
    }
}

/// Env steps per iteration, on average over the runs (exact for a fixed rollout; whole-episode
/// rollouts vary); none for Q-learning, whose iterations are episodes of any length.
fn steps_per_iteration(algo: Algo, runs: &[SweepRun]) -> Value {
    if algo == Algo::QLearning {
        return Value::Null;
    }
    let per: Vec<f64> = runs.iter().map(|r| r.summary.env_steps as f64 / r.summary.iterations.max(1) as f64).collect();
    json!(round1(mean_sd(&per).0))
}

/// One seed's curve as the page's line: at each stored point, the mean of the iteration means
/// over the points spanning its last 100 episodes. Returns (iteration, mean) pairs.
fn smoothed(run: &SweepRun) -> Vec<(u64, f64)> {
    let s = &run.summary;
    let episodes_per_iteration = s.episodes as f64 / s.iterations.max(1) as f64;
    let window_iterations = (SOLVED_EPISODES as f64 / episodes_per_iteration.max(1e-9)).max(1.0);
    // Stored curves are thinned to every k-th iteration.
    let stride = (s.iterations.max(1) as f64 / run.curve.len().max(1) as f64).max(1.0);
    let window = (window_iterations / stride).round().max(1.0) as usize;
    let mut out = Vec::new();
    for (i, &(iteration, _, mean)) in run.curve.iter().enumerate() {
        if mean.is_none() {
            continue;
        }
        let ys: Vec<f64> = run.curve[i.saturating_sub(window - 1)..=i].iter().filter_map(|c| c.2).collect();
        out.push((iteration, ys.iter().sum::<f64>() / ys.len() as f64));
    }
    out
}

/// `[iteration, mean, min, max]` over seeds at `GRID` iterations up to the shortest run's end;
/// iterations are counted from 1, as on the page.
fn ghost(runs: &[SweepRun]) -> Value {
    let lines: Vec<Vec<(u64, f64)>> = runs.iter().map(smoothed).collect();
    let end = lines.iter().map(|l| l.last().map_or(0, |p| p.0)).min().unwrap_or(0);
    let mut points = Vec::new();
    for j in 0..GRID {
        let at = (end as f64 * j as f64 / (GRID - 1) as f64).round() as u64;
        // Each seed's value at `at`: its latest point at or before it.
        let ys: Vec<f64> =
            lines.iter().filter_map(|l| l.iter().take_while(|p| p.0 <= at).last().map(|p| p.1)).collect();
        if ys.len() < lines.len() {
            continue;
        }
        let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &y| (l.min(y), h.max(y)));
        points.push(json!([at + 1, round1(mean_sd(&ys).0), round1(lo), round1(hi)]));
    }
    Value::Array(points)
}
