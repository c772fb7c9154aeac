//! `sweep`: the study's experiment done properly — one hyperparameter (GAE λ for A2C/PPO, α for
//! Q-learning) over several values and seeds, a FRESH agent for every run (the study carried
//! its networks from one λ to the next), runs in parallel across cores; then a Figure 3-like
//! plot (mean over seeds with a min–max band), a Table 1-like table of seconds per 1000
//! iterations, and the iteration at which 300 was first reached by the study's rule (best
//! training episode of an iteration) and by Gymnasium's (mean of 100 deterministic evaluation
//! episodes on unseen seeds).

use std::fs;
use std::path::PathBuf;

use clap::Args;
use walker_lab::algo::Algo;

use super::args::RunArgs;
use super::batch::{planned, run_jobs, Batch, Job, CHECKPOINT_SECONDS};
use super::batch_outputs::write_outputs;
use super::run::{default_budget, Budget};

#[derive(Args)]
#[command(group(clap::ArgGroup::new("algorithm").required(true).args(["algo"])))]
pub struct SweepArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Values of the swept parameter, comma-separated (default: the study's λs, or its αs for
    /// Q-learning).
    #[arg(long, value_delimiter = ',')]
    pub values: Option<Vec<f64>>,
    /// Seeds per value (1, 2, …).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub seeds: u64,
    /// Iterations per run (Q-learning: episodes); default 1000, as in the study.
    #[arg(long, conflicts_with = "steps", value_parser = clap::value_parser!(u64).range(1..))]
    pub iterations: Option<u64>,
    /// Env steps per run instead of iterations.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Evaluate every n iterations (100 episodes by default, on the selection seeds), for the
    /// first iteration whose mean reaches 300 and the best policy; 0 turns it off.
    #[arg(long, default_value_t = 50)]
    pub eval_every: u64,
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    pub eval_episodes: u64,
    /// Each run's checkpoint every n iterations (0: only by time); an interrupted sweep, run
    /// again, continues its half-finished runs from their checkpoints.
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Each run's checkpoint every this many seconds (0: not by time).
    #[arg(long, default_value_t = CHECKPOINT_SECONDS, allow_negative_numbers = true)]
    pub checkpoint_seconds: f64,
    /// Runs in parallel (each on one thread).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Output directory: sweep.svg (the study's statistic), sweep_mean.svg, table.md,
    /// sweep.json, and runs/<param>=<value>/seed<n>/ per run (metrics, policy, summary). A run
    /// already finished there with the same settings is reused, so an interrupted sweep resumes.
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long)]
    pub json: bool,
    /// Write the runs to FILE as a plan (one JSON object per run) instead of running them:
    /// `run-job FILE --index N` runs one, `scripts/ray_sweep.py FILE` all of them on a Ray
    /// cluster; this command run again without `--plan` then renders from the collected runs.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
}

pub fn sweep(a: SweepArgs) -> Result<(), String> {
    // Ctrl-C checkpoints the running runs and stops; the same command continues them.
    super::checkpointing::check_seconds(a.checkpoint_seconds)?;
    super::interrupts::catch_interrupts();
    let algo = a.run.algo();
    let (param, study) = algo.study_sweep();
    let values = a.values.clone().unwrap_or(study.to_vec());
    if values.is_empty() {
        return Err("--values: give at least one value".into());
    }
    let env = a.run.env.config()?;
    // Validate every configuration before starting anything.
    let mut jobs = Vec::new();
    for &v in &values {
        let mut run_args = a.run.clone();
        if algo == Algo::QLearning {
            run_args.lr = Some(v);
        } else {
            run_args.lambda = Some(v);
        }
        let config = run_args.config(a.steps).map_err(|e| format!("{param} = {v}: {e}"))?;
        for seed in 1..=a.seeds {
            let name = format!("{param}={v}/seed{seed}");
            let dir = a.out.join("runs").join(&name);
            jobs.push(Job { value: v, seed, config: config.clone(), dir, name });
        }
    }
    let budget = match (a.iterations, a.steps) {
        (Some(i), _) => Budget::Iterations(i),
        (None, Some(s)) => Budget::Steps(s),
        (None, None) => match default_budget(&jobs[0].config) {
            Budget::Steps(s) => Budget::Steps(s),
            Budget::Iterations(_) => Budget::Iterations(1000),
        },
    };
    fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let batch = Batch {
        env,
        preset: a.run.preset(),
        budget,
        eval_every: a.eval_every,
        eval_episodes: a.eval_episodes,
        test_first_seed: 0,
        param,
        json: a.json,
        metrics: true,
        policies: true,
        checkpoint_every: a.checkpoint_every,
        checkpoint_seconds: a.checkpoint_seconds,
    };
    if let Some(file) = &a.plan {
        return super::plan::write_for(file, &planned(&[(&jobs, &batch)]));
    }
    eprintln!("sweep: {} runs ({} values × {} seeds) on {} threads", jobs.len(), values.len(), a.seeds, a.threads);
    let runs = run_jobs(&jobs, &batch, a.threads)?;
    let (table, summary) = write_outputs(&a.out, algo, a.run.preset().name(), param, &values, &runs, a.eval_episodes)?;
    if a.json {
        println!("{summary}");
    } else {
        print!("{table}");
        println!("wrote {}", a.out.display());
    }
    Ok(())
}
