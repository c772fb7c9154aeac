//! A batch's outputs (the Figure 3-like plots, the Table 1-like table, sweep.json) and the
//! statistics over seeds the report's tables share.

use std::fmt::Write as _;
use std::fs;
use std::path::Path;

use serde_json::json;
use walker_lab::algo::Algo;

use super::batch::SweepRun;
use super::plot::{line_chart, Series};
use super::run::RunSummary;

/// How the swept parameter is written in tables and legends: α for "alpha", else λ.
pub fn symbol(param: &str) -> &'static str {
    if param == "alpha" {
        "α"
    } else {
        "λ"
    }
}

/// Mean and min–max band over seeds at each iteration every run of the group reached.
fn band(runs: &[&SweepRun], pick: impl Fn(&(u64, Option<f64>, Option<f64>)) -> Option<f64>) -> Series {
    let len = runs.iter().map(|r| r.curve.len()).min().unwrap_or(0);
    let (mut points, mut b) = (Vec::new(), Vec::new());
    for i in 0..len {
        let ys: Vec<f64> = runs.iter().filter_map(|r| pick(&r.curve[i])).collect();
        if ys.is_empty() {
            continue;
        }
        let x = runs[0].curve[i].0 as f64;
        let mean = ys.iter().sum::<f64>() / ys.len() as f64;
        let (lo, hi) = ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &y| (l.min(y), h.max(y)));
        points.push((x, mean));
        b.push((x, lo, hi));
    }
    Series { label: String::new(), points, band: Some(b) }
}

/// Mean and sample standard deviation (0 for a single value).
pub fn mean_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len().max(1) as f64;
    let m = xs.iter().sum::<f64>() / n;
    let sd = if xs.len() > 1 { (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    (m, sd)
}

/// The half-width of a 95% confidence interval for the mean of `xs` (Student's t, n − 1
/// degrees of freedom); NaN for fewer than two values.
pub fn ci95_half_width(xs: &[f64]) -> f64 {
    // t quantiles at 0.975 for 1..=10 degrees of freedom, then the normal's.
    const T975: [f64; 10] = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228];
    if xs.len() < 2 {
        return f64::NAN;
    }
    let t = T975.get(xs.len() - 2).copied().unwrap_or(1.96);
    t * mean_sd(xs).1 / (xs.len() as f64).sqrt()
}

pub fn write_outputs(
    out: &Path,
    algo: Algo,
    preset: &str,
    param: &str,
    values: &[f64],
    runs: &[SweepRun],
    eval_episodes: u64,
) -> Result<(String, serde_json::Value), String> {
    let symbol = symbol(param);
    let unit = if algo == Algo::QLearning { "episode" } else { "iteration" };
    let mut best_series = Vec::new();
    let mut mean_series = Vec::new();
    let mut table = String::new();
    writeln!(
        table,
        "| {symbol} | seeds | s per 1000 {unit}s (mean ± sd) | first {unit} with best episode ≥ 300 (the study's rule) | first {unit} with evaluation mean ≥ 300 (Gymnasium's rule) | final evaluation mean ± sd ({eval_episodes} episodes) |"
    )
    .expect("string");
    writeln!(table, "|---|---|---|---|---|---|").expect("string");
    for &v in values {
        let group: Vec<&SweepRun> = runs.iter().filter(|r| r.value == v).collect();
        if group.is_empty() {
            continue;
        }
        let mut s = band(&group, |c| c.1);
        s.label = format!("{symbol} = {v}");
        best_series.push(s);
        let mut s = band(&group, |c| c.2);
        s.label = format!("{symbol} = {v}");
        mean_series.push(s);
        let per_1000: Vec<f64> =
            group.iter().map(|r| r.summary.train_seconds * 1000.0 / r.summary.iterations.max(1) as f64).collect();
        let (t, tsd) = mean_sd(&per_1000);
        let firsts = |f: &dyn Fn(&RunSummary) -> Option<u64>| {
            group
                .iter()
                .map(|r| f(&r.summary).map_or("never".to_string(), |i| i.to_string()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let evals: Vec<f64> = group.iter().filter_map(|r| r.summary.eval.as_ref().map(|e| e.mean)).collect();
        let (em, esd) = mean_sd(&evals);
        writeln!(
            table,
            "| {v} | {} | {t:.1} ± {tsd:.1} | {} | {} | {em:.1} ± {esd:.1} |",
            group.len(),
            firsts(&|s| s.first_iteration_max_300),
            firsts(&|s| s.first_iteration_eval_300)
        )
        .expect("string");
    }
    let title = format!("{} ({preset}): {symbol} sweep, fresh agent per run, mean and min–max over seeds", algo.name());
    let (best_label, mean_label) = if algo == Algo::QLearning {
        ("episode return", "episode return")
    } else {
        ("best training episode of the iteration (the study's statistic)", "mean training episode of the iteration")
    };
    line_chart(&out.join("sweep.svg").to_string_lossy(), &title, unit, best_label, &best_series)?;
    if algo != Algo::QLearning {
        line_chart(&out.join("sweep_mean.svg").to_string_lossy(), &title, unit, mean_label, &mean_series)?;
    }
    fs::write(out.join("table.md"), &table).map_err(|e| e.to_string())?;
    let summary = json!({ "summary": "sweep", "algo": algo.name(), "preset": preset, "param": param, "values": values,
        "runs": runs.iter().map(|r| json!({ "value": r.value, "run": r.summary })).collect::<Vec<_>>() });
    fs::write(out.join("sweep.json"), serde_json::to_string_pretty(&summary).expect("json"))
        .map_err(|e| e.to_string())?;
    Ok((table, summary))
}
