//! One training run, shared by `train` and every run of a sweep or the report: its options, what
//! it measured, and the loop to the end of its budget (timing only collection and updates). Its
//! evaluations, the stop rule and the finishing step are in `evaluation.rs`.

use std::time::Instant;

use serde::{Deserialize, Serialize};
use walker_lab::algo::checkpoint::Checkpoint;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{self, AlgoConfig, EpisodeRecord, EvalStop, Preset, QTableStats, Trainer};
use walker_lab::env::episodes::Summary;
use walker_lab::env::EnvConfig;

use super::checkpointing::{self, Checkpointing, CurvePoint, Progress};
use super::evaluation::periodic_evaluation;
pub use super::evaluation::{finish, BestPolicy, EvalPoint};
use super::gymnasium::GymCheck;
use super::print::progress_bar;
use super::run_files::RunFiles;

/// Whether an evaluation solves BipedalWalker-v3 (the core's rule, `algo::solved`).
pub fn solved(s: &Summary) -> bool {
    algo::solved(s.episodes, s.mean)
}

pub use walker_lab::algo::solved::{SELECTION_SEEDS, TEST_SEEDS};

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// How a run ends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Budget {
    Iterations(u64),
    Steps(u64),
}

/// The budget when none is given: 1000 iterations (as in the study) for Q-learning and the
/// whole-episode presets, else the config's own step count.
pub fn default_budget(config: &AlgoConfig) -> Budget {
    match config {
        AlgoConfig::QLearning(_) => Budget::Iterations(1000),
        AlgoConfig::A2c(c) if c.whole_episodes => Budget::Iterations(1000),
        AlgoConfig::Ppo(c) if c.whole_episodes => Budget::Iterations(1000),
        AlgoConfig::A2c(c) => Budget::Steps(c.total_steps),
        AlgoConfig::Ppo(c) => Budget::Steps(c.total_steps),
    }
}

/// What a finished run measured.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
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
    /// Wall-clock seconds from the start to the end of that evaluation: training, periodic
    /// evaluations and I/O, the time a user waits for a solving policy (`--until-solved`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_eval_300_wall_seconds: Option<f64>,
    /// Seconds of the final evaluations on the held-out seeds (best and final policy), apart.
    #[serde(default)]
    pub test_eval_seconds: f64,
    /// Whether the run stopped at its first solving evaluation (`--until-solved`; with
    /// `--solved-in both`, the first that also solved in Gymnasium's env).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stopped_solved: bool,
    /// With `--solved-in both`: every check in Gymnasium's env, one after each periodic
    /// evaluation that solved on our port (their seconds are in `eval_seconds` too).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gymnasium_checks: Vec<GymCheck>,
    /// With a stop margin above 0 (`--stop-margin`): the wall-clock seconds at the evaluation,
    /// or the check after it, that solved with the margin to spare, the one the run stopped at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin_met_wall_seconds: Option<f64>,
    /// With `--until-solved`: the periodic evaluations in a row, up to the latest, that met the
    /// stop's rule for one evaluation (solved, with the margin, and with `--solved-in both` its
    /// check too).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stop_streak: u64,
    /// With a stop streak above 1 (`--stop-streak`): the wall-clock seconds at the evaluation,
    /// or the check after it, that completed the streak, the one the run stopped at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub streak_met_wall_seconds: Option<f64>,
    /// Wall-clock seconds spent in periodic evaluations, apart from `train_seconds`.
    #[serde(default)]
    pub eval_seconds: f64,
    /// The first seed of the held-out evaluation at the end (0 before test blocks existed).
    #[serde(default)]
    pub test_first_seed: u64,
    /// Every periodic evaluation (selection seeds, see [`SELECTION_SEEDS`]).
    pub evaluations: Vec<EvalPoint>,
    /// The policy with the best periodic evaluation, evaluated on the held-out seeds.
    pub best: Option<BestPolicy>,
    /// Q-learning: states in the table, stored (state, action) values, heap bytes.
    pub q_table: Option<QTableStats>,
    /// The deterministic evaluation at the end.
    pub eval: Option<Summary>,
    pub solved: bool,
    /// Why training stopped early, if it diverged ("diverged at iteration N: … is not finite");
    /// the best policy so far is kept and evaluated, the final one is not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged: Option<String>,
}

/// Everything one run is given.
pub struct RunOptions {
    pub config: AlgoConfig,
    pub env: EnvConfig,
    /// Network init, exploration, training episodes' terrain.
    pub seed: u64,
    /// Written into the summary and the policy files.
    pub preset: Preset,
    pub budget: Budget,
    /// Evaluate every n iterations on the selection seeds; 0: never.
    pub eval_every: u64,
    /// Episodes per evaluation: periodic ones (at least 1) and the held-out one at the end
    /// (none when 0).
    pub eval_episodes: u64,
    /// The held-out evaluation's seeds are test_first_seed..test_first_seed + eval_episodes.
    pub test_first_seed: u64,
    /// Threads for training (the same bits for any number, `walker_lab::par`) and evaluation.
    pub threads: usize,
    /// Show a progress bar and the periodic evaluations on stderr.
    pub progress: bool,
    /// Where and how often to write checkpoints (none: never).
    pub checkpoint: Option<Checkpointing>,
    /// Stop at the first periodic evaluation that solves (mean ≥ 300 over ≥ 100 episodes on the
    /// selection seeds), before the budget; the best policy, the solving one, is then scored on
    /// the held-out seeds.
    pub until_solved: bool,
    /// With `until_solved`: solved must also hold in Gymnasium's own env, checked on its
    /// selection seeds after each evaluation that solves on our port, with each policy checked
    /// written into this directory (`gymnasium-check-ITERATION.json`; `train --solved-in both`).
    pub gymnasium_check: Option<std::path::PathBuf>,
    /// With `until_solved`: points above 300 that a stop asks for, of the periodic evaluation
    /// and (with `gymnasium_check`) of the check in Gymnasium's env (`train --stop-margin`; 0:
    /// the rule itself). "Solved" is still the one rule; only when to stop changes.
    pub stop_margin: f64,
    /// With `until_solved`: when its evaluations and checks give up (`train --eval-stop`).
    pub eval_stop: EvalStop,
    /// With `until_solved`: evaluations in a row that must meet the stop's rule (`train
    /// --stop-streak`; 1: the first stops).
    pub stop_streak: u64,
}

/// What `run` hands back: the trainer at the end, what it measured (every episode, the curve
/// of every iteration), and the policy file of the best periodic evaluation (none without
/// `eval_every`; [`finish`] sets its preset).
pub struct RunOutput {
    pub trainer: Trainer,
    pub summary: RunSummary,
    pub episodes: Vec<EpisodeRecord>,
    pub curve: Vec<CurvePoint>,
    pub best: Option<PolicyFile>,
}

/// Trains to the end of the budget, from the start or from a checkpoint of the same run
/// (`resume`), writing each iteration's metrics and each finished training episode to `files`,
/// and checkpoints as `opts.checkpoint` says (also at the end and when interrupted).
pub fn run(
    opts: &RunOptions,
    resume: Option<(Checkpoint, Progress)>,
    files: &mut RunFiles,
) -> Result<RunOutput, String> {
    walker_lab::par::with_threads(opts.threads, || run_on_threads(opts, resume, files))
}

fn run_on_threads(
    opts: &RunOptions,
    resume: Option<(Checkpoint, Progress)>,
    files: &mut RunFiles,
) -> Result<RunOutput, String> {
    let budget = opts.budget;
    let (mut trainer, mut p) = match resume {
        Some((core, progress)) => {
            opts.matches(&core, &progress)?;
            (Trainer::from_checkpoint(&core)?, progress)
        }
        None => (Trainer::new(&opts.config, &opts.env, opts.seed)?, Progress::new(opts.stored())),
    };
    let mut best = p.best.as_deref().map(PolicyFile::from_json).transpose().map_err(|e| format!("checkpoint: {e}"))?;
    let t0 = Instant::now();
    let clock_start = p.clock_seconds;
    let clock = move || clock_start + t0.elapsed().as_secs_f64();
    trainer.set_clock(Box::new(clock));
    let bar = progress_bar(budget, opts.progress);
    bar.set_position(position(budget, &trainer));
    let mut summary = std::mem::take(&mut p.summary);
    summary.algo = opts.config.algo().name().to_string();
    summary.seed = opts.seed;
    let mut last_checkpoint = (trainer.iteration(), Instant::now());
    loop {
        let solved_now = opts.until_solved && summary.solved_for_stop(opts);
        let done = solved_now
            || match budget {
                Budget::Iterations(n) => trainer.iteration() >= n,
                Budget::Steps(n) => trainer.global_step() >= n,
            };
        summary.stopped_solved = solved_now;
        let stop = super::interrupts::interrupted();
        if let Some(cp) = &opts.checkpoint {
            let due = cp.due(trainer.iteration() - last_checkpoint.0, last_checkpoint.1.elapsed().as_secs_f64());
            if done || stop || due {
                p.summary = summary.clone();
                p.clock_seconds = clock();
                p.best = best.as_ref().map(PolicyFile::to_json);
                p.files = files.marks()?;
                checkpointing::save(&cp.path, trainer.checkpoint(&opts.env, opts.seed)?, &p)?;
                last_checkpoint = (trainer.iteration(), Instant::now());
            }
        }
        if done {
            break;
        }
        if stop {
            bar.finish_and_clear();
            let saved =
                opts.checkpoint.as_ref().map_or(String::new(), |cp| format!("; checkpoint in {}", cp.path.display()));
            return Err(format!(
                "interrupted at iteration {} ({} env steps){saved}",
                trainer.iteration(),
                trainer.global_step()
            ));
        }
        // Train a slice.
        let (slice, limit) = match budget {
            Budget::Steps(n) => ((n - trainer.global_step()).min(2048), u64::MAX),
            Budget::Iterations(n) => (2048, n),
        };
        let t = Instant::now();
        let report = match trainer.train_until(slice, limit) {
            Ok(report) => report,
            Err(why) if trainer.diverged().is_some() => {
                p.train_seconds += t.elapsed().as_secs_f64();
                bar.suspend(|| eprintln!("{why}"));
                summary.diverged = Some(why);
                break;
            }
            Err(e) => return Err(e),
        };
        p.train_seconds += t.elapsed().as_secs_f64();
        for e in &report.episodes {
            files.episode(e)?;
        }
        p.episodes.extend(report.episodes);
        // Its iterations, and the periodic evaluations.
        for m in report.iterations {
            files.iteration(&m)?;
            let it = m.iteration + 1;
            if let Some(r) = m.episodic_return_mean {
                bar.set_message(format!("return {r:.1}"));
            }
            p.curve.push((m.iteration, m.episodic_return_max, m.episodic_return_mean));
            // A slice ends at most a few iterations past an evaluation point; evaluating the
            // policy as it is at the slice's end is then a conservative (later) estimate.
            if opts.eval_every > 0 && it % opts.eval_every == 0 {
                periodic_evaluation(opts, &trainer, p.train_seconds, &clock, &bar, &mut summary, &mut best)?;
                if summary.first_iteration_eval_300.is_some() && summary.first_eval_300_wall_seconds.is_none() {
                    summary.first_eval_300_wall_seconds = Some(clock());
                }
                if opts.until_solved && summary.solved_for_stop(opts) {
                    break; // the rest of the slice's iterations were trained after the solving policy
                }
            }
        }
        bar.set_position(position(budget, &trainer));
    }
    bar.finish_and_clear();
    files.flush()?;
    summary.iterations = trainer.iteration();
    summary.env_steps = trainer.global_step();
    summary.episodes = p.episodes.len() as u64;
    summary.train_seconds = p.train_seconds;
    summary.env_steps_per_second = trainer.global_step() as f64 / p.train_seconds.max(1e-9);
    summary.q_table = trainer.table_stats();
    let milestones = trainer.milestones();
    summary.first_iteration_max_300 = milestones.first_iteration_max_300;
    summary.first_iteration_mean100_300 = milestones.first_iteration_mean100_300;
    Ok(RunOutput { trainer, summary, episodes: p.episodes, curve: p.curve, best })
}

fn position(budget: Budget, trainer: &Trainer) -> u64 {
    match budget {
        Budget::Iterations(_) => trainer.iteration(),
        Budget::Steps(_) => trainer.global_step(),
    }
}
