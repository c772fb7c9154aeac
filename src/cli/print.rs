//! Episodes and their summaries as lines of text (or JSON), for the commands that play episodes,
//! and a training run's progress bar.

use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use walker_lab::env::episodes::{EpisodeReport, Summary};

use super::run::Budget;

/// A set of episodes in one line (or one JSON object), under `label`.
pub fn print_summary(label: &str, s: &Summary, json: bool) {
    if json {
        println!("{}", json!({ "summary": label, "stats": s }));
    } else {
        println!(
            "{label}: {} episodes, mean {:.1}, median {:.1}, std {:.1}, min {:.1}, max {:.1}, ≥300 {:.0}%, fell {:.0}%, finished {:.0}%, mean length {:.0}, mean final x {:.1} m",
            s.episodes, s.mean, s.median, s.std, s.min, s.max, 100.0 * s.share_300, 100.0 * s.share_fell,
            100.0 * s.share_finished, s.mean_length, s.mean_final_x
        );
    }
}

/// One episode as a line of text: seed, return, length, how far, how it ended.
pub fn episode_line(r: &EpisodeReport) -> String {
    let end = if r.fell {
        "fell"
    } else if r.finished {
        "finished"
    } else {
        "time limit"
    };
    format!("seed {:>5}  return {:>8.2}  length {:>4}  final x {:>6.2} m  {end}", r.seed, r.ret, r.length, r.final_x)
}

/// A run's progress bar over its budget (hidden unless `show`).
pub fn progress_bar(budget: Budget, show: bool) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let (len, unit) = match budget {
        Budget::Iterations(n) => (n, "iterations"),
        Budget::Steps(n) => (n, "steps"),
    };
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}}"))
            .expect("template")
            .progress_chars("=> "),
    );
    bar
}
