//! `train`: one run to the end, writing metrics, episodes, the policies, a reward plot and the
//! summary into one directory.

use std::fs;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;
use walker_lab::algo::checkpoint::Checkpoint;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{AlgoConfig, EpisodeRecord, EvalStop, Preset, SOLVED_EPISODES};

use super::args::{RunArgs, SeedArg};
use super::checkpointing::{self, Checkpointing, CurvePoint, Progress};
use super::plot::{line_chart, moving_average, Series};
use super::run::{default_budget, finish, run, Budget, RunOptions, RunOutput, RunSummary};
use super::run_files::RunFiles;

#[derive(Args)]
#[command(group(clap::ArgGroup::new("algorithm").required(true).args(["algo", "resume"])))]
pub struct TrainArgs {
    #[command(flatten)]
    pub run: RunArgs,
    /// Run seed (network init, exploration, training episodes' terrain), or `random`: drawn from
    /// the OS, printed to stderr and recorded in run.json and summary.json.
    #[arg(long, default_value = "1", value_parser = SeedArg::parse, allow_negative_numbers = true)]
    pub seed: SeedArg,
    /// Stop after this many iterations (Q-learning: episodes).
    #[arg(long, conflicts_with = "steps", value_parser = clap::value_parser!(u64).range(1..))]
    pub iterations: Option<u64>,
    /// Stop after this many env steps (also the horizon of learning-rate annealing).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: Option<u64>,
    /// Output directory (created): metrics.jsonl, episodes.csv, policy.json, rewards.svg,
    /// run.json, summary.json, checkpoint.json.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in DIR from its checkpoint.json, to the end of its budget, with the
    /// same results as a run never stopped (its settings come from the checkpoint).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["algo", "out", "seed", "iterations", "steps", "set", "lambda", "lr", "critic_lr", "gamma", "envs", "hardcore", "physics", "eval_episodes", "test_first_seed", "eval_every"])]
    pub resume: Option<PathBuf>,
    /// Also write the checkpoint every n iterations (0: only by time, at the end and on Ctrl-C).
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Write the checkpoint every this many seconds (0: not by time). Ctrl-C or SIGTERM writes
    /// one and stops; a second Ctrl-C stops at once.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub checkpoint_seconds: f64,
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
    /// Stop at the first periodic evaluation that solves (mean ≥ 300 over the --eval-episodes,
    /// at least 100, selection seeds): the time to solve. That policy (best-policy.json) is then
    /// scored on the held-out seeds; the summary gives the wall-clock, training, evaluation and
    /// test-evaluation seconds apart. A periodic evaluation stops, in blocks of 10 episodes, as
    /// soon as it cannot solve even if every episode left scored the most any episode can (its
    /// summary entry says `stopped_after`); a solving one always plays them all. Needs
    /// --eval-every.
    #[arg(long, conflicts_with = "resume")]
    pub until_solved: bool,
    /// Where --until-solved's "solved" must hold: `port` (our env, the default) or `both`: then
    /// each periodic evaluation that solves on our port is followed by one of the same policy in
    /// Gymnasium's own Box2D env (scripts/gymnasium_eval.py in target/gymnasium-venv, from the
    /// repository's root, on its seeds 1,000,000.., over --threads processes, stopped once it
    /// cannot solve), and the run stops at the first policy that solves in both. The checks are
    /// in summary.json (`gymnasium_checks`) and their seconds in the evaluation time.
    #[arg(long, value_enum, default_value_t = SolvedIn::Port, requires = "until_solved", conflicts_with = "resume")]
    pub solved_in: SolvedIn,
    /// Points above 300 that --until-solved asks of the solving evaluation and, with
    /// `--solved-in both`, of the check in Gymnasium's env before it stops (0: the rule itself).
    /// A policy a point over 300 on 100 selection episodes goes either way on the next 100: of
    /// the stored stops under 302 in our port, 11 of 24 missed our port's test block, of those
    /// at 302 or more none (docs/solve/README.md, *Stops close to 300*). "Solved" itself is
    /// unchanged.
    #[arg(long, default_value_t = 0.0, value_parser = super::args::stop_margin, requires = "until_solved", conflicts_with = "resume")]
    pub stop_margin: f64,
    /// With --until-solved: when an evaluation (and a check in Gymnasium's env) gives up after a
    /// block of 10 episodes. `bound`: once even a perfect score on every episode left could not
    /// reach a solving mean, so a solving evaluation is never cut short. `likely`: also once a
    /// normal prediction from the episodes so far gives a solving mean less than a 1-in-1000
    /// chance (`algo::unlikely_to_solve`); quicker on gaits that score 270-295, and it may cut
    /// short one that would just have solved. "Solved" itself is unchanged.
    #[arg(long, default_value = "bound", value_parser = EvalStop::parse, requires = "until_solved", conflicts_with = "resume")]
    pub eval_stop: EvalStop,
    /// With --until-solved: periodic evaluations in a row that must each meet the stop's rule
    /// (solved, with --stop-margin's points to spare, and with `--solved-in both` its check in
    /// Gymnasium's env too) before the run stops; the run's policy is the last one's. 1, the
    /// default, stops at the first. A stop on the first can catch a gait at the moment its
    /// curve crosses 300, which then falls on the test block (docs/solve/README.md, *Two
    /// solving evaluations in a row*). "Solved" itself is unchanged.
    #[arg(long, default_value_t = 1, value_parser = super::args::stop_streak, requires = "until_solved", conflicts_with = "resume")]
    pub stop_streak: u64,
    /// Threads for training and evaluation (default: every core). Any number gives the same
    /// run, bit for bit.
    #[arg(long, default_value_t = super::parallel::threads(), value_parser = super::args::at_least_one)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

/// `--solved-in`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SolvedIn {
    Port,
    Both,
}

pub fn train(a: TrainArgs) -> Result<(), String> {
    checkpointing::check_seconds(a.checkpoint_seconds)?;
    let (dir, opts, resume, mut files) = match &a.resume {
        Some(dir) => resumed(&a, dir)?,
        None => fresh(&a)?,
    };
    super::interrupts::catch_interrupts();
    files.echo = a.json;
    let out = |name: &str| dir.join(name);
    let mut result = run(&opts, resume, &mut files)?;
    finish(&opts, &mut result, Some(|name: &str, file: &PolicyFile| write(&out(name), &file.to_json())))?;
    let RunOutput { summary, episodes, curve, .. } = result;
    plot_run(&out("rewards.svg"), &opts.config, &summary, &episodes, &curve)?;
    write(&out("summary.json"), &serde_json::to_string_pretty(&summary).expect("json"))?;
    if a.json {
        println!("{}", json!({ "summary": "train", "run": summary, "out": dir }));
    } else {
        print_run_summary(&summary);
        println!("wrote {}", dir.display());
    }
    // A diverged run has written what it has (summary.json says why), and exits non-zero.
    match summary.diverged {
        Some(why) => Err(format!("{why} (the run's files, its best policy if any, are in {})", dir.display())),
        None => Ok(()),
    }
}

type Start = (PathBuf, RunOptions, Option<(Checkpoint, Progress)>, RunFiles);

/// A new run in `--out`, which must not hold an unfinished one.
fn fresh(a: &TrainArgs) -> Result<Start, String> {
    let dir = a.out.clone().expect("clap requires --out without --resume");
    let env = a.run.env.config()?;
    let config = a.run.config(a.steps)?;
    let budget = match (a.iterations, a.steps) {
        (Some(i), _) => Budget::Iterations(i),
        (None, Some(s)) => Budget::Steps(s),
        (None, None) => default_budget(&config),
    };
    if a.until_solved && a.eval_every == 0 {
        return Err("--until-solved stops at a solving periodic evaluation: give --eval-every N (N ≥ 1)".into());
    }
    if a.until_solved && a.eval_episodes < SOLVED_EPISODES as u64 {
        return Err(format!(
            "--until-solved: solved means a mean ≥ 300 over {SOLVED_EPISODES} episodes, so --eval-episodes must be at least {SOLVED_EPISODES}, got {}",
            a.eval_episodes
        ));
    }
    if a.solved_in == SolvedIn::Both {
        if let Some(why) = super::gymnasium::unavailable() {
            return Err(format!("--solved-in both plays Gymnasium's env, and there is {why}"));
        }
    }
    let checkpoint = dir.join(checkpointing::FILE);
    if checkpoint.exists() && !dir.join("summary.json").exists() {
        return Err(format!(
            "{} holds an unfinished run ({}): continue it with `walker-lab train --resume {}`, or remove it first",
            dir.display(),
            checkpoint.display(),
            dir.display()
        ));
    }
    // Drawn once every check has passed, so a refused command prints no seed.
    let seed = a.seed.resolve()?;
    fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    // A finished run's outputs are replaced: its old checkpoint must not outlive them.
    let _ = fs::remove_file(&checkpoint);
    let files = RunFiles::create(&dir, true, true)?;
    let opts = RunOptions {
        config,
        env,
        seed,
        preset: a.run.preset(),
        budget,
        eval_every: a.eval_every,
        eval_episodes: a.eval_episodes,
        test_first_seed: a.test_first_seed,
        threads: a.threads,
        progress: true,
        checkpoint: Some(checkpoint_at(a, &dir)),
        until_solved: a.until_solved,
        gymnasium_check: (a.solved_in == SolvedIn::Both).then(|| dir.clone()),
        stop_margin: a.stop_margin,
        eval_stop: a.eval_stop,
        stop_streak: a.stop_streak,
    };
    // What the run is: its config, env and seed, and how it evaluates and stops (the options its
    // checkpoint keeps, so the two cannot disagree).
    let run_json = json!({ "algo": opts.config.algo(), "preset": opts.preset, "seed": seed, "env": opts.env,
                           "config": opts.config.to_json(), "options": opts.stored() });
    write(&dir.join("run.json"), &serde_json::to_string_pretty(&run_json).expect("json"))?;
    Ok((dir, opts, None, files))
}

/// The run in `--resume DIR`, as its checkpoint left it.
fn resumed(a: &TrainArgs, dir: &Path) -> Result<Start, String> {
    let (core, progress) = checkpointing::load(&dir.join(checkpointing::FILE))?;
    let config = AlgoConfig::from_stored(core.algo, &core.config).map_err(|e| format!("checkpoint: {e}"))?;
    let o = &progress.options;
    let opts = RunOptions {
        config,
        env: core.env.clone(),
        seed: core.seed,
        preset: Preset::parse(&o.preset).map_err(|e| format!("checkpoint: {e}"))?,
        budget: o.budget,
        eval_every: o.eval_every,
        eval_episodes: o.eval_episodes,
        test_first_seed: o.test_first_seed,
        threads: a.threads,
        progress: true,
        checkpoint: Some(checkpoint_at(a, dir)),
        until_solved: o.until_solved,
        gymnasium_check: o.solved_in_both.then(|| dir.to_path_buf()),
        stop_margin: o.stop_margin,
        eval_stop: o.eval_stop,
        stop_streak: o.stop_streak,
    };
    let files = RunFiles::resume(dir, &progress.files)?;
    eprintln!(
        "resuming {} ({}), seed {} at iteration {} ({} env steps)",
        core.algo.name(),
        o.preset,
        core.seed,
        core.iteration,
        core.global_step
    );
    Ok((dir.to_path_buf(), opts, Some((core, progress)), files))
}

fn checkpoint_at(a: &TrainArgs, dir: &Path) -> Checkpointing {
    Checkpointing {
        path: dir.join(checkpointing::FILE),
        every_iterations: a.checkpoint_every,
        every_seconds: a.checkpoint_seconds,
    }
}

fn plot_run(
    path: &Path,
    config: &AlgoConfig,
    summary: &RunSummary,
    episodes: &[EpisodeRecord],
    curve: &[CurvePoint],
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
    let max: Vec<(f64, f64)> = curve.iter().filter_map(|&(i, max, _)| Some((i as f64, max?))).collect();
    let mean: Vec<(f64, f64)> = curve.iter().filter_map(|&(i, _, mean)| Some((i as f64, mean?))).collect();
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
            "  deterministic evaluation, seeds {}..{}: mean {:.1} ± {:.1}, ≥ 300 {:.0}%, fell {:.0}% — {}",
            s.test_first_seed,
            s.test_first_seed + e.episodes as u64,
            e.mean,
            e.std,
            100.0 * e.share_300,
            100.0 * e.share_fell,
            if s.solved { "solved (mean ≥ 300 over 100 episodes)" } else { "not solved" }
        );
    }
    // The best policy of a run that stopped solved is the solving one.
    if let (true, Some(b), Some(wall)) = (s.stopped_solved, &s.best, s.solved_wall_seconds()) {
        let both = if s.gymnasium_checks.is_empty() { "" } else { " (on our port and in Gymnasium's env)" };
        let when = match s.stop_streak {
            0 | 1 => "at the first solving evaluation".to_string(),
            n => format!("after {n} solving evaluations in a row"),
        };
        println!(
            "  solved{both}: stopped {when}, {wall:.1} s of wall-clock after the start ({} env steps, {:.1} s training, {:.1} s periodic evaluation); test evaluation {:.1} s more",
            b.at.global_step, b.at.train_seconds, s.eval_seconds, s.test_eval_seconds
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
                "  best policy (iteration {}, {} steps; {:.1} on the selection seeds), seeds {}..{}: mean {:.1} ± {:.1}, ≥ 300 {:.0}% — {}",
                b.at.iteration,
                b.at.global_step,
                b.at.mean,
                s.test_first_seed,
                s.test_first_seed + e.episodes as u64,
                e.mean,
                e.std,
                100.0 * e.share_300,
                if b.solved { "solved" } else { "not solved" }
            );
        }
    }
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}
