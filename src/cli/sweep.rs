//! `sweep`: the study's experiment done properly — one hyperparameter (GAE λ for A2C/PPO, α for
//! Q-learning) over several values and seeds, a FRESH agent for every run (the study carried
//! its networks from one λ to the next), runs in parallel across cores; then a Figure 3-like
//! plot (mean over seeds with a min–max band), a Table 1-like table of seconds per 1000
//! iterations, and the iteration at which 300 was first reached by the study's rule (best
//! training episode of an iteration) and by Gymnasium's (mean of 100 deterministic evaluation
//! episodes on unseen seeds).

use std::fmt::Write as _;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use clap::Args;
use serde::{Deserialize, Serialize};
use serde_json::json;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{Algo, AlgoConfig, IterationMetrics, Preset};
use walker_lab::env::episodes::Summary;
use walker_lab::env::EnvConfig;

use super::plot::{line_chart, Series};
use super::train::{default_budget, evaluate_parallel, run, Budget, RunArgs, RunSummary};

/// The study's λ values (A2C, PPO) and learning rates α (Q-learning).
pub const STUDY_LAMBDAS: [f64; 6] = [0.50, 0.70, 0.90, 0.95, 0.97, 0.99];
pub const STUDY_ALPHAS: [f64; 8] = [1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.5, 0.7, 0.9];

#[derive(Args)]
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
}

/// One finished run of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepRun {
    pub value: f64,
    pub summary: RunSummary,
    /// Per iteration: (iteration, best episode, mean episode) — the curves.
    pub curve: Vec<(u64, Option<f64>, Option<f64>)>,
}

/// One run to do: the swept value, the seed, the full config, where its files go.
pub struct Job {
    pub value: f64,
    pub seed: u64,
    pub config: AlgoConfig,
    pub dir: PathBuf,
}

/// What every run of a batch shares.
pub struct Batch<'a> {
    pub env: EnvConfig,
    pub preset: Preset,
    pub budget: Budget,
    pub eval_every: u64,
    pub eval_episodes: u64,
    /// Names the swept parameter in progress lines ("lambda", "alpha").
    pub param: &'a str,
    pub json: bool,
    /// Also write metrics.jsonl and the policy files (the report keeps only what it commits).
    pub metrics: bool,
    pub policies: bool,
}

/// Curves longer than this are thinned (every k-th iteration, and the last) before they are
/// stored: a plot cannot show more, and A2C's 39,000 iterations would make megabytes.
const CURVE_POINTS: usize = 2000;

fn thin<T: Clone>(v: Vec<T>) -> Vec<T> {
    if v.len() <= CURVE_POINTS {
        return v;
    }
    let k = v.len().div_ceil(CURVE_POINTS);
    let last = v.last().cloned();
    let mut out: Vec<T> = v.into_iter().step_by(k).collect();
    out.extend(last);
    out
}

pub fn sweep(a: SweepArgs) -> Result<(), String> {
    let algo = a.run.algo();
    let (param, values) = match (algo, &a.values) {
        (Algo::QLearning, v) => ("alpha", v.clone().unwrap_or(STUDY_ALPHAS.to_vec())),
        (_, v) => ("lambda", v.clone().unwrap_or(STUDY_LAMBDAS.to_vec())),
    };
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
            jobs.push((v, seed, config.clone()));
        }
    }
    let budget = match (a.iterations, a.steps) {
        (Some(i), _) => Budget::Iterations(i),
        (None, Some(s)) => Budget::Steps(s),
        (None, None) => match default_budget(&jobs[0].2) {
            Budget::Steps(s) => Budget::Steps(s),
            Budget::Iterations(_) => Budget::Iterations(1000),
        },
    };
    fs::create_dir_all(&a.out).map_err(|e| format!("{}: {e}", a.out.display()))?;
    let jobs: Vec<Job> = jobs
        .into_iter()
        .map(|(value, seed, config)| Job {
            value,
            seed,
            config,
            dir: a.out.join("runs").join(format!("{param}={value}")).join(format!("seed{seed}")),
        })
        .collect();
    let batch = Batch {
        env,
        preset: a.run.preset(),
        budget,
        eval_every: a.eval_every,
        eval_episodes: a.eval_episodes,
        param,
        json: a.json,
        metrics: true,
        policies: true,
    };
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

/// Runs `jobs` on `threads` threads, each run on one thread; stops at the first failure. A run
/// whose directory already holds the result of the same config and budget is not run again, so
/// an interrupted batch resumes.
pub fn run_jobs(jobs: &[Job], batch: &Batch, threads: usize) -> Result<Vec<SweepRun>, String> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<SweepRun>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let threads = threads.clamp(1, jobs.len().max(1));
    let param = batch.param;
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= jobs.len() || failure.lock().expect("lock").is_some() {
                    break;
                }
                let job = &jobs[i];
                let (v, seed) = (job.value, job.seed);
                match one_run(job, batch) {
                    Ok((r, resumed)) => {
                        if batch.json {
                            println!("{}", json!({ "run": { "value": r.value, "summary": &r.summary }, "resumed": resumed }));
                        } else {
                            let s = &r.summary;
                            eprintln!(
                                "  {} ({}) {param} = {v}, seed {seed}{}: {} iterations in {:.1} s, best-episode 300 at {:?}, eval 300 at {:?}, final eval {:.1}",
                                s.algo,
                                s.preset,
                                if resumed { " (already done)" } else { "" },
                                s.iterations,
                                s.train_seconds,
                                s.first_iteration_max_300,
                                s.first_iteration_eval_300,
                                s.eval.as_ref().map_or(f64::NAN, |e| e.mean)
                            );
                        }
                        results.lock().expect("lock").push(r);
                    }
                    Err(e) => *failure.lock().expect("lock") = Some(format!("{param} = {v}, seed {seed}: {e}")),
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    let mut runs = results.into_inner().expect("lock");
    runs.sort_by(|x, y| x.value.total_cmp(&y.value).then(x.summary.seed.cmp(&y.summary.seed)));
    Ok(runs)
}

/// The file a finished run leaves in its directory: what it was, and what it measured.
#[derive(Serialize, Deserialize)]
struct Stored {
    /// The config as JSON text: compared as text, since numbers parsed back from JSON may
    /// differ in the last bit.
    config: String,
    budget: String,
    eval_every: u64,
    eval_episodes: u64,
    run: SweepRun,
}

fn one_run(job: &Job, batch: &Batch) -> Result<(SweepRun, bool), String> {
    let dir = &job.dir;
    let (config, env, seed) = (&job.config, &batch.env, job.seed);
    let config_text = config.to_json().to_string();
    let key = |stored: &Stored| {
        stored.config == config_text
            && stored.budget == format!("{:?}", batch.budget)
            && stored.eval_every == batch.eval_every
            && stored.eval_episodes == batch.eval_episodes
    };
    let result_file = dir.join("result.json");
    if let Some(stored) =
        fs::read_to_string(&result_file).ok().and_then(|t| serde_json::from_str::<Stored>(&t).ok()).filter(key)
    {
        return Ok((stored.run, true));
    }
    fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut metrics: Box<dyn Write> = if batch.metrics {
        Box::new(fs::File::create(dir.join("metrics.jsonl")).map(std::io::BufWriter::new).map_err(|e| e.to_string())?)
    } else {
        Box::new(std::io::sink())
    };
    let mut curve = Vec::new();
    // Evaluation during the run uses this run's thread only, so runs stay independent.
    let super::train::RunOutput { trainer, mut summary, best, .. } = run(
        config,
        env,
        seed,
        batch.budget,
        batch.eval_every,
        batch.eval_episodes,
        1,
        false,
        |m: &IterationMetrics| {
            curve.push((m.iteration, m.episodic_return_max, m.episodic_return_mean));
            writeln!(metrics, "{}", serde_json::to_string(m).expect("json")).map_err(|e| e.to_string())
        },
        |_| Ok(()),
    )?;
    metrics.flush().map_err(|e| e.to_string())?;
    summary.preset = batch.preset.name().to_string();
    if batch.policies {
        let file = PolicyFile::from_trainer(&trainer, Some(batch.preset), env, seed)?;
        fs::write(dir.join("policy.json"), file.to_json()).map_err(|e| e.to_string())?;
    }
    if let Some(mut best) = best {
        best.preset = Some(batch.preset);
        if batch.policies {
            fs::write(dir.join("best-policy.json"), best.to_json()).map_err(|e| e.to_string())?;
        }
        if let Some(b) = summary.best.as_mut() {
            let s = Summary::of(&evaluate_parallel(&best.policy()?, env, 0..batch.eval_episodes, 1)?);
            b.solved = s.episodes >= 100 && s.mean >= 300.0;
            b.eval = Some(s);
        }
    }
    let reports = evaluate_parallel(&trainer.policy(), env, 0..batch.eval_episodes, 1)?;
    let s = Summary::of(&reports);
    summary.solved = s.episodes >= 100 && s.mean >= 300.0;
    summary.eval = Some(s);
    fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary).expect("json"))
        .map_err(|e| e.to_string())?;
    let run = SweepRun { value: job.value, summary, curve: thin(curve) };
    let stored = Stored {
        config: config_text.clone(),
        budget: format!("{:?}", batch.budget),
        eval_every: batch.eval_every,
        eval_episodes: batch.eval_episodes,
        run,
    };
    fs::write(&result_file, serde_json::to_string(&stored).expect("json")).map_err(|e| e.to_string())?;
    Ok((stored.run, false))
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

#[allow(clippy::too_many_arguments)] // the sweep's results and how to label them
pub fn write_outputs(
    out: &Path,
    algo: Algo,
    preset: &str,
    param: &str,
    values: &[f64],
    runs: &[SweepRun],
    eval_episodes: u64,
) -> Result<(String, serde_json::Value), String> {
    let symbol = if param == "alpha" { "α" } else { "λ" };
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
