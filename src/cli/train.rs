//! `train`: one run to the end, writing metrics, episodes, the policies, a reward plot and the
//! summary into one directory.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{AlgoConfig, EpisodeRecord, IterationMetrics};

use super::args::RunArgs;
use super::plot::{line_chart, moving_average, Series};
use super::run::{default_budget, finish, run, Budget, RunOptions, RunOutput, RunSummary};

#[derive(Args)]
pub struct TrainArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Run seed (network init, exploration, training episodes' terrain).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many iterations (Q-learning: episodes).
    #[arg(long, conflicts_with = "steps", value_parser = clap::value_parser!(u64).range(1..))]
    pub iterations: Option<u64>,
    /// Stop after this many env steps (also the horizon of learning-rate annealing).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Output directory (created): metrics.jsonl, episodes.csv, policy.json, rewards.svg,
    /// run.json, summary.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Deterministic evaluation episodes at the end (seeds test-first-seed.., never used in
    /// training).
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: u64,
    /// First seed of the evaluation at the end: 0, or 2000000 for the block of test seeds that
    /// nothing was tuned on (see the README's *Seeds*).
    #[arg(long, default_value_t = 0)]
    pub test_first_seed: u64,
    /// Also evaluate every n iterations (0: only at the end), on separate selection seeds
    /// (1,000,000 onwards): for the iteration at which the 100-episode mean first reaches 300,
    /// and to keep the best policy seen (best-policy.json), which is then evaluated on the
    /// held-out seeds like the final one.
    #[arg(long, default_value_t = 0)]
    pub eval_every: u64,
    /// Threads for evaluation (training itself is one thread).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

pub fn train(a: TrainArgs) -> Result<(), String> {
    let env = a.run.env.config()?;
    let config = a.run.config(a.steps)?;
    let budget = match (a.iterations, a.steps) {
        (Some(i), _) => Budget::Iterations(i),
        (None, Some(s)) => Budget::Steps(s),
        (None, None) => default_budget(&config),
    };
    fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let out = |name: &str| a.out.join(name);
    let run_json = json!({ "algo": config.algo(), "preset": a.run.preset(), "seed": a.seed, "env": env, "config": config.to_json() });
    write(&out("run.json"), &serde_json::to_string_pretty(&run_json).expect("json"))?;

    let mut metrics_file = create(&out("metrics.jsonl"))?;
    let mut episodes_file = create(&out("episodes.csv"))?;
    writeln!(episodes_file, "{}", EpisodeRecord::CSV_HEADER).map_err(io)?;
    let opts = RunOptions {
        config,
        env,
        seed: a.seed,
        preset: a.run.preset(),
        budget,
        eval_every: a.eval_every,
        eval_episodes: a.eval_episodes,
        test_first_seed: a.test_first_seed,
        threads: a.threads,
        progress: true,
    };
    let json_out = a.json;
    let mut result = run(
        &opts,
        |m| {
            writeln!(metrics_file, "{}", serde_json::to_string(m).expect("json")).map_err(io)?;
            if json_out {
                println!("{}", serde_json::to_string(m).expect("json"));
            }
            Ok(())
        },
        |e| writeln!(episodes_file, "{}", e.csv_row()).map_err(io),
    )?;
    metrics_file.flush().map_err(io)?;
    episodes_file.flush().map_err(io)?;
    finish(&opts, &mut result, Some(|name: &str, file: &PolicyFile| write(&out(name), &file.to_json())))?;
    let RunOutput { summary, episodes, iterations, .. } = result;
    plot_run(&out("rewards.svg"), &opts.config, &summary, &episodes, &iterations)?;
    write(&out("summary.json"), &serde_json::to_string_pretty(&summary).expect("json"))?;
    if a.json {
        println!("{}", json!({ "summary": "train", "run": summary, "out": a.out }));
    } else {
        print_run_summary(&summary);
        println!("wrote {}", a.out.display());
    }
    // A diverged run has written what it has (summary.json says why), and exits non-zero.
    match summary.diverged {
        Some(why) => Err(format!("{why} (the run's files, its best policy if any, are in {})", a.out.display())),
        None => Ok(()),
    }
}

fn plot_run(
    path: &Path,
    config: &AlgoConfig,
    summary: &RunSummary,
    episodes: &[EpisodeRecord],
    iterations: &[IterationMetrics],
) -> Result<(), String> {
    let title = format!("{} ({}), seed {}", summary.algo, summary.preset, summary.seed);
    let mut series = Vec::new();
    if matches!(config, AlgoConfig::QLearning(_)) {
        let ys: Vec<f64> = episodes.iter().map(|e| e.episodic_return).collect();
        series.push(Series { label: "episode return".into(), points: enumerate(&ys), band: None });
        series.push(Series {
            label: "mean of the last 100".into(),
            points: enumerate(&moving_average(&ys, 100)),
            band: None,
        });
        return line_chart(&path.to_string_lossy(), &title, "episode", "return", &series);
    }
    let max: Vec<(f64, f64)> =
        iterations.iter().filter_map(|m| Some((m.iteration as f64, m.episodic_return_max?))).collect();
    let mean: Vec<(f64, f64)> =
        iterations.iter().filter_map(|m| Some((m.iteration as f64, m.episodic_return_mean?))).collect();
    series.push(Series { label: "best episode of the iteration (the study's curve)".into(), points: max, band: None });
    series.push(Series { label: "mean episode of the iteration".into(), points: mean, band: None });
    line_chart(&path.to_string_lossy(), &title, "iteration", "return", &series)
}

fn enumerate(ys: &[f64]) -> Vec<(f64, f64)> {
    ys.iter().enumerate().map(|(i, &y)| (i as f64, y)).collect()
}

fn print_run_summary(s: &RunSummary) {
    let opt = |v: Option<u64>| v.map_or("never".to_string(), |i| format!("iteration {i}"));
    println!(
        "{} ({}), seed {}: {} iterations, {} env steps, {} episodes in {:.1} s of training ({:.0} env steps/s)",
        s.algo, s.preset, s.seed, s.iterations, s.env_steps, s.episodes, s.train_seconds, s.env_steps_per_second
    );
    println!(
        "  reached 300: best training episode (the study's rule) {}; mean of 100 training episodes {}; evaluation {}",
        opt(s.first_iteration_max_300),
        opt(s.first_iteration_mean100_300),
        opt(s.first_iteration_eval_300)
    );
    if let Some(q) = s.q_table {
        println!(
            "  Q-table: {} states, {} stored values, {:.1} MB (dense float64 rows, as the study's, would need {:.1} MB)",
            q.states,
            q.entries,
            q.bytes as f64 / 1e6,
            q.states as f64 * q.actions as f64 * 8.0 / 1e6
        );
    }
    if let Some(e) = &s.eval {
        println!(
            "  deterministic evaluation, seeds 0..{}: mean {:.1} ± {:.1}, ≥ 300 {:.0}%, fell {:.0}% — {}",
            e.episodes,
            e.mean,
            e.std,
            100.0 * e.share_300,
            100.0 * e.share_fell,
            if s.solved { "solved (mean ≥ 300 over 100 episodes)" } else { "not solved" }
        );
    }
    if let (Some(b), Some(first)) = (&s.best, s.first_eval_300_steps) {
        println!(
            "  first solving evaluation after {first} env steps, {:.1} s of training; best at iteration {}",
            s.first_eval_300_seconds.unwrap_or(0.0),
            b.at.iteration
        );
    }
    if let Some(b) = &s.best {
        if let Some(e) = &b.eval {
            println!(
                "  best policy (iteration {}, {} steps; {:.1} on the selection seeds), seeds 0..{}: mean {:.1} ± {:.1}, ≥ 300 {:.0}% — {}",
                b.at.iteration,
                b.at.global_step,
                b.at.mean,
                e.episodes,
                e.mean,
                e.std,
                100.0 * e.share_300,
                if b.solved { "solved" } else { "not solved" }
            );
        }
    }
}

fn create(path: &Path) -> Result<BufWriter<File>, String> {
    File::create(path).map(BufWriter::new).map_err(|e| format!("{}: {e}", path.display()))
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn io(e: std::io::Error) -> String {
    format!("writing output: {e}")
}
