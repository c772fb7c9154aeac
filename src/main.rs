//! `walker-lab`: the native command line. Every subcommand that reports figures takes `--json`
//! and then prints one JSON object per line, the summary last.

mod cli;

use clap::{Parser, Subcommand};
use cli::bench::{self, BenchArgs};
use cli::env_cmds::{self, CheckArgs, HeuristicArgs, ReplayArgs, TuneArgs};
use cli::eval::{self as eval_cmd, ActArgs, ConfigArgs, EvalArgs};
use cli::sweep::{self, SweepArgs};
use cli::train::{self as train_cmd, TrainArgs};

#[derive(Parser)]
#[command(
    name = "walker-lab",
    version,
    about = "Walker Lab: BipedalWalker-v3 on rapier2d; Q-learning, A2C and PPO on a pure-Rust MLP"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Train one agent (Q-learning, A2C or PPO) and write metrics, the policy and a reward plot.
    Train(TrainArgs),
    /// The study's experiment, properly: λ (or α) × seeds, a fresh agent per run, in parallel.
    Sweep(SweepArgs),
    /// Re-run the study's experiments (paper presets, fresh agents, 3 seeds) and the tuned
    /// presets, and write docs/REPORT.md with its figures and tables.
    Report(cli::report::ReportArgs),
    /// Run one run of a plan (`sweep --plan`, `report --plan`), or print how far each has got.
    RunJob(cli::run_job::RunJobArgs),
    /// Write the page's copy of the study's results (www/study.json: ghost curves and final
    /// evaluations per λ) from the report's stored runs; runs nothing.
    StudyData(cli::report::study_data::StudyDataArgs),
    /// Evaluate a policy file deterministically (mean or greedy action) on unseen seeds.
    Eval(EvalArgs),
    /// Print a policy's deterministic action for each observation read from stdin (JSON lines).
    Act(ActArgs),
    /// Print a preset's full config as JSON (the fields `--set` accepts, with their values).
    Config(ConfigArgs),
    /// Run the scripted heuristic controller over a range of seeds.
    Heuristic(HeuristicArgs),
    /// Throughput on one thread: env steps/s, MLP forward/backward, whole training loops.
    Bench(BenchArgs),
    /// Replay Gymnasium's recorded heuristic trace open-loop and report per-step deviation.
    Replay(ReplayArgs),
    /// Fidelity checks for one physics setting: motor check, baselines, replay, heuristic.
    Check(CheckArgs),
    /// Re-tune the heuristic's constants with CMA-ES on training seeds, then test on others.
    TuneHeuristic(TuneArgs),
}

fn main() {
    // Rust ignores SIGPIPE, so println! into a closed pipe (`walker-lab heuristic | head`) panics;
    // restore the default action: the process ends quietly, like any Unix filter.
    #[cfg(unix)]
    // SAFETY: called first thing, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    // The same matrix kernel built for the widest vectors this CPU has (same bits), and a pool
    // of threads for a run's parallel steps (same bits for any number): every core, or as many
    // as `train --threads` asks for.
    #[cfg(not(target_arch = "wasm32"))]
    {
        walker_lab::native::install_fastest_kernel();
        let wanted = match &cli.command {
            Command::Train(a) => a.threads,
            Command::Bench(a) => a.threads,
            _ => 1,
        };
        walker_lab::native::install_threads(wanted.max(cli::parallel::threads()));
    }
    let result = match cli.command {
        Command::Train(a) => train_cmd::train(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Report(a) => cli::report::report(a),
        Command::RunJob(a) => cli::run_job::run_job(a),
        Command::StudyData(a) => cli::report::study_data::study_data(a),
        Command::Eval(a) => eval_cmd::eval(a),
        Command::Act(a) => eval_cmd::act(a),
        Command::Config(a) => eval_cmd::config(a),
        Command::Heuristic(a) => env_cmds::heuristic(a),
        Command::Bench(a) => bench::bench(a),
        Command::Replay(a) => env_cmds::replay(a),
        Command::Check(a) => env_cmds::check(a),
        Command::TuneHeuristic(a) => env_cmds::tune(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        // Stopped by Ctrl-C or SIGTERM (after checkpointing): the shell's code for SIGINT.
        std::process::exit(if cli::interrupts::interrupted() { 130 } else { 2 });
    }
}
