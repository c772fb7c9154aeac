//! `train`: one run to the end, writing metrics, the policy and a reward plot; and the run
//! loop and parallel evaluation that `sweep` and `eval` share.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{
    evaluate, Algo, AlgoConfig, EpisodeRecord, IterationMetrics, Policy, Preset, QTableStats, Trainer,
};
use walker_lab::env::episodes::{EpisodeReport, Summary};
use walker_lab::env::EnvConfig;

use super::env_cmds::{parallel_map, EnvArgs};
use super::plot::{line_chart, moving_average, Series};

/// The knobs shared by `train` and `sweep`: algorithm, preset and overrides.
#[derive(Args, Clone)]
pub struct RunArgs {
    /// q-learning, a2c or ppo.
    #[arg(long, value_parser = ["q-learning", "a2c", "ppo"])]
    pub algo: String,
    /// paper (the study's settings, bugs fixed) or tuned (ours).
    #[arg(long, default_value = "tuned", value_parser = ["paper", "tuned"])]
    pub preset: String,
    /// GAE λ in [0, 1] (A2C, PPO).
    #[arg(long, allow_negative_numbers = true)]
    pub lambda: Option<f64>,
    /// Learning rate: the actor's for A2C/PPO, α for Q-learning; in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub lr: Option<f64>,
    /// Critic learning rate (A2C, PPO), in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub critic_lr: Option<f64>,
    /// Discount γ in (0, 1].
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Parallel environments (A2C, PPO), 1 to 64.
    #[arg(long)]
    pub envs: Option<u64>,
    /// Any other config fields as a JSON object, e.g. '{"epochs":4,"actor":{"hidden":[64,64]}}'
    /// (`walker-lab config --algo ppo --preset tuned` prints them all).
    #[arg(long, value_name = "JSON")]
    pub set: Option<String>,
    #[command(flatten)]
    pub env: EnvArgs,
}

impl RunArgs {
    pub fn algo(&self) -> Algo {
        Algo::parse(&self.algo).expect("clap checked")
    }

    pub fn preset(&self) -> Preset {
        Preset::parse(&self.preset).expect("clap checked")
    }

    /// The preset with the flags and `--set` on top, validated.
    pub fn config(&self, total_steps: Option<u64>) -> Result<AlgoConfig, String> {
        let algo = self.algo();
        let mut o = serde_json::Map::new();
        let gaussian = algo != Algo::QLearning;
        if let Some(l) = self.lambda {
            if !gaussian {
                return Err("--lambda is GAE's λ (A2C, PPO); Q-learning's learning rate is --lr (α)".into());
            }
            o.insert("lambda".into(), json!(l));
        }
        if let Some(lr) = self.lr {
            o.insert(if gaussian { "actor_lr" } else { "alpha" }.into(), json!(lr));
        }
        if let Some(lr) = self.critic_lr {
            if !gaussian {
                return Err("--critic-lr applies to A2C and PPO".into());
            }
            o.insert("critic_lr".into(), json!(lr));
        }
        if let Some(g) = self.gamma {
            o.insert("gamma".into(), json!(g));
        }
        if let Some(n) = self.envs {
            if !gaussian {
                return Err("--envs applies to A2C and PPO (Q-learning runs one env)".into());
            }
            o.insert("num_envs".into(), json!(n));
        }
        if let (Some(steps), true) = (total_steps, gaussian) {
            o.insert("total_steps".into(), json!(steps));
        }
        let mut overrides = Value::Object(o);
        if let Some(text) = &self.set {
            let set: Value = serde_json::from_str(text).map_err(|e| format!("--set: not JSON: {e}"))?;
            if !set.is_object() {
                return Err("--set must be a JSON object".into());
            }
            merge_into(&mut overrides, set);
        }
        AlgoConfig::from_preset(algo, self.preset(), &overrides)
    }
}

fn merge_into(base: &mut Value, patch: Value) {
    if let (Value::Object(b), Value::Object(p)) = (base, patch) {
        for (k, v) in p {
            b.insert(k, v);
        }
    }
}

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
    /// Deterministic evaluation episodes at the end (seeds 0..n, never used in training).
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: u64,
    /// Also evaluate every n iterations (0: only at the end), on separate selection seeds
    /// (1,000,000 onwards): for the iteration at which the 100-episode mean first reaches 300,
    /// and to keep the best policy seen (best-policy.json), which is then evaluated on the
    /// held-out seeds 0..n like the final one.
    #[arg(long, default_value_t = 0)]
    pub eval_every: u64,
    /// Threads for evaluation (training itself is one thread).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

/// How a run ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Budget {
    Iterations(u64),
    Steps(u64),
}

/// What a finished run measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSummary {
    pub algo: String,
    pub preset: String,
    pub seed: u64,
    pub iterations: u64,
    pub env_steps: u64,
    pub episodes: u64,
    /// Training time in seconds: collection and updates only (no evaluation, plotting or I/O).
    pub train_seconds: f64,
    pub env_steps_per_second: f64,
    /// The study's rule: the first iteration whose best training episode reached 300.
    pub first_iteration_max_300: Option<u64>,
    /// The first iteration at which the mean of the last 100 training episodes reached 300.
    pub first_iteration_mean100_300: Option<u64>,
    /// Gymnasium's rule at the periodic evaluations: first iteration whose deterministic
    /// evaluation mean reached 300.
    pub first_iteration_eval_300: Option<u64>,
    /// Env steps and training seconds at that first solving evaluation.
    pub first_eval_300_steps: Option<u64>,
    pub first_eval_300_seconds: Option<f64>,
    /// Every periodic evaluation (selection seeds, see [`SELECTION_SEEDS`]).
    pub evaluations: Vec<EvalPoint>,
    /// The policy with the best periodic evaluation, evaluated on the held-out seeds.
    pub best: Option<BestPolicy>,
    /// Q-learning: states in the table, stored (state, action) values, heap bytes.
    pub q_table: Option<QTableStats>,
    /// The deterministic evaluation at the end.
    pub eval: Option<Summary>,
    pub solved: bool,
}

/// Periodic evaluations use these seeds, apart from the final evaluation's 0..n and from
/// training's (≥ 2^63), so choosing the best policy on them does not bias its reported score.
pub const SELECTION_SEEDS: u64 = 1_000_000;

/// One periodic evaluation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalPoint {
    pub iteration: u64,
    pub global_step: u64,
    pub train_seconds: f64,
    pub mean: f64,
    pub std: f64,
    pub share_300: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BestPolicy {
    /// When it was taken, and its score on the selection seeds.
    pub at: EvalPoint,
    /// Its deterministic evaluation on the held-out seeds 0..n.
    pub eval: Option<Summary>,
    pub solved: bool,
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
    writeln!(episodes_file, "episode,global_step,iteration,episodic_return,episodic_length,terminated").map_err(io)?;
    let json_out = a.json;
    let result = run(
        &config,
        &env,
        a.seed,
        budget,
        a.eval_every,
        a.eval_episodes.max(1),
        a.threads,
        true,
        |m| {
            writeln!(metrics_file, "{}", serde_json::to_string(m).expect("json")).map_err(io)?;
            if json_out {
                println!("{}", serde_json::to_string(m).expect("json"));
            }
            Ok(())
        },
        |e| {
            writeln!(
                episodes_file,
                "{},{},{},{},{},{}",
                e.episode, e.global_step, e.iteration, e.episodic_return, e.episodic_length, e.terminated
            )
            .map_err(io)
        },
    )?;
    metrics_file.flush().map_err(io)?;
    episodes_file.flush().map_err(io)?;
    let RunOutput { trainer, mut summary, episodes, iterations, best } = result;
    summary.preset = a.run.preset().name().to_string();

    // Policies first: an evaluation or plotting failure must not lose the trained weights.
    let file = PolicyFile::from_trainer(&trainer, Some(a.run.preset()), &env, a.seed)?;
    write(&out("policy.json"), &file.to_json())?;
    if let Some(mut best) = best {
        best.preset = Some(a.run.preset());
        write(&out("best-policy.json"), &best.to_json())?;
        if let Some(b) = summary.best.as_mut().filter(|_| a.eval_episodes > 0) {
            let s = Summary::of(&evaluate_parallel(&best.policy()?, &env, 0..a.eval_episodes, a.threads)?);
            b.solved = s.episodes >= 100 && s.mean >= 300.0;
            b.eval = Some(s);
        }
    }
    if a.eval_episodes > 0 {
        let reports = evaluate_parallel(&trainer.policy(), &env, 0..a.eval_episodes, a.threads)?;
        let s = Summary::of(&reports);
        summary.solved = s.episodes >= 100 && s.mean >= 300.0;
        summary.eval = Some(s);
    }
    plot_run(&out("rewards.svg"), &config, &summary, &episodes, &iterations)?;
    write(&out("summary.json"), &serde_json::to_string_pretty(&summary).expect("json"))?;
    if a.json {
        println!("{}", json!({ "summary": "train", "run": summary, "out": a.out }));
    } else {
        print_run_summary(&summary);
        println!("wrote {}", a.out.display());
    }
    Ok(())
}

pub fn default_budget(config: &AlgoConfig) -> Budget {
    match config {
        AlgoConfig::QLearning(_) => Budget::Iterations(1000),
        AlgoConfig::A2c(c) if c.whole_episodes => Budget::Iterations(1000),
        AlgoConfig::Ppo(c) if c.whole_episodes => Budget::Iterations(1000),
        AlgoConfig::A2c(c) => Budget::Steps(c.total_steps),
        AlgoConfig::Ppo(c) => Budget::Steps(c.total_steps),
    }
}

/// What `run` hands back: the trainer at the end, what it measured, and the policy file of the
/// best periodic evaluation (none without `eval_every`; its preset is left for the caller).
pub struct RunOutput {
    pub trainer: Trainer,
    pub summary: RunSummary,
    pub episodes: Vec<EpisodeRecord>,
    pub iterations: Vec<IterationMetrics>,
    pub best: Option<PolicyFile>,
}

/// One training run to the end of its budget, timing only collection and updates.
#[allow(clippy::too_many_arguments)] // the run's settings, spelled out
pub fn run(
    config: &AlgoConfig,
    env: &EnvConfig,
    seed: u64,
    budget: Budget,
    eval_every: u64,
    eval_episodes: u64,
    threads: usize,
    progress: bool,
    mut on_iteration: impl FnMut(&IterationMetrics) -> Result<(), String>,
    mut on_episode: impl FnMut(&EpisodeRecord) -> Result<(), String>,
) -> Result<RunOutput, String> {
    let mut trainer = Trainer::new(config, env, seed)?;
    let t0 = Instant::now();
    trainer.set_clock(Box::new(move || t0.elapsed().as_secs_f64()));
    let bar = if progress {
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
    } else {
        ProgressBar::hidden()
    };
    let mut episodes = Vec::new();
    let mut iterations: Vec<IterationMetrics> = Vec::new();
    let mut summary = RunSummary {
        algo: config.algo().name().to_string(),
        preset: String::new(),
        seed,
        iterations: 0,
        env_steps: 0,
        episodes: 0,
        train_seconds: 0.0,
        env_steps_per_second: 0.0,
        first_iteration_max_300: None,
        first_iteration_mean100_300: None,
        first_iteration_eval_300: None,
        first_eval_300_steps: None,
        first_eval_300_seconds: None,
        evaluations: Vec::new(),
        best: None,
        q_table: None,
        eval: None,
        solved: false,
    };
    let mut recent: std::collections::VecDeque<f64> = std::collections::VecDeque::new();
    let mut train_seconds = 0.0;
    let mut best: Option<PolicyFile> = None;
    loop {
        let done = match budget {
            Budget::Iterations(n) => trainer.iteration() >= n,
            Budget::Steps(n) => trainer.global_step() >= n,
        };
        if done {
            break;
        }
        let (slice, limit) = match budget {
            Budget::Steps(n) => ((n - trainer.global_step()).min(2048), u64::MAX),
            Budget::Iterations(n) => (2048, n),
        };
        let t = Instant::now();
        let report = trainer.train_until(slice, limit)?;
        train_seconds += t.elapsed().as_secs_f64();
        for e in &report.episodes {
            on_episode(e)?;
            recent.push_back(e.episodic_return);
            if recent.len() > 100 {
                recent.pop_front();
            }
            if recent.len() == 100 && summary.first_iteration_mean100_300.is_none() {
                let mean = recent.iter().sum::<f64>() / 100.0;
                if mean >= 300.0 {
                    summary.first_iteration_mean100_300 = Some(e.iteration);
                }
            }
        }
        episodes.extend(report.episodes);
        for m in report.iterations {
            if summary.first_iteration_max_300.is_none() && m.episodic_return_max.is_some_and(|r| r >= 300.0) {
                summary.first_iteration_max_300 = Some(m.iteration);
            }
            on_iteration(&m)?;
            let it = m.iteration + 1;
            if let Some(r) = m.episodic_return_mean {
                bar.set_message(format!("return {r:.1}"));
            }
            iterations.push(m);
            // A slice ends at most a few iterations past an evaluation point; evaluating the
            // policy as it is at the slice's end is then a conservative (later) estimate.
            if eval_every > 0 && it % eval_every == 0 {
                let seeds = SELECTION_SEEDS..SELECTION_SEEDS + eval_episodes;
                let s = Summary::of(&evaluate_parallel(&trainer.policy(), env, seeds, threads)?);
                let point = EvalPoint {
                    iteration: trainer.iteration() - 1,
                    global_step: trainer.global_step(),
                    train_seconds,
                    mean: s.mean,
                    std: s.std,
                    share_300: s.share_300,
                };
                if progress {
                    bar.suspend(|| {
                        eprintln!(
                            "evaluation at iteration {} ({} steps): {:.1} ± {:.1}, ≥ 300 {:.0}%",
                            point.iteration,
                            point.global_step,
                            s.mean,
                            s.std,
                            100.0 * s.share_300
                        )
                    });
                }
                if s.mean >= 300.0 && s.episodes >= 100 && summary.first_iteration_eval_300.is_none() {
                    summary.first_iteration_eval_300 = Some(point.iteration);
                    summary.first_eval_300_steps = Some(point.global_step);
                    summary.first_eval_300_seconds = Some(train_seconds);
                }
                if summary.best.as_ref().is_none_or(|b| s.mean > b.at.mean) {
                    best = Some(PolicyFile::from_trainer(&trainer, None, env, seed)?);
                    summary.best = Some(BestPolicy { at: point.clone(), eval: None, solved: false });
                }
                summary.evaluations.push(point);
            }
        }
        bar.set_position(match budget {
            Budget::Iterations(_) => trainer.iteration(),
            Budget::Steps(_) => trainer.global_step(),
        });
    }
    bar.finish_and_clear();
    summary.iterations = trainer.iteration();
    summary.env_steps = trainer.global_step();
    summary.episodes = episodes.len() as u64;
    summary.train_seconds = train_seconds;
    summary.env_steps_per_second = trainer.global_step() as f64 / train_seconds.max(1e-9);
    summary.q_table = trainer.table_stats();
    Ok(RunOutput { trainer, summary, episodes, iterations, best })
}

/// Deterministic evaluation over `seeds`, split across threads (each with its own env).
pub fn evaluate_parallel(
    policy: &Policy,
    env: &EnvConfig,
    seeds: std::ops::Range<u64>,
    threads: usize,
) -> Result<Vec<EpisodeReport>, String> {
    env.validate()?;
    let seeds: Vec<u64> = seeds.collect();
    parallel_map(env, &seeds, threads, |e, seed| evaluate(policy, e, [seed]).map(|mut r| r.remove(0)))
        .into_iter()
        .collect()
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

pub fn print_run_summary(s: &RunSummary) {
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
