//! `report`: the study's experiments re-run properly, and `docs/REPORT.md` written from the
//! results. The `paper` presets over the study's values — Q-learning's eight α (1000 episodes),
//! A2C's and PPO's six λ (1000 iterations) — then the `tuned` presets on their full budgets and
//! tuned PPO on hardcore terrain; every run a fresh agent, several seeds, periodic deterministic
//! evaluations on selection seeds, the final and best policies scored on held-out seeds.
//! Runs are resumable, a half-finished one from its checkpoint (see `batch::run_jobs`);
//! `--quick` runs the same pipeline on a tiny budget, which a test does so the report cannot rot.

mod markdown;
pub mod study_data;

use std::fs;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;
use walker_lab::algo::{Algo, AlgoConfig, Preset, STUDY_ALPHAS, STUDY_LAMBDAS};
use walker_lab::env::{EnvConfig, Randomization};

use super::batch::{self, planned, run_groups, Batch, Job, SweepRun, CHECKPOINT_SECONDS};
use super::batch_outputs::write_outputs;
use super::gymnasium::{self, GymScore};
use super::run::{Budget, TEST_SEEDS};

/// Gymnasium scores of the runs' best policies, by (experiment, swept value's bits, seed).
pub(crate) type GymScores = std::collections::HashMap<(&'static str, u64, u64), GymScore>;

#[derive(Args)]
pub struct ReportArgs {
    /// The same pipeline on a tiny budget (a few iterations, 2 evaluation episodes), in seconds.
    #[arg(long)]
    pub quick: bool,
    /// Seeds per value (the study ran one).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=10))]
    pub seeds: u64,
    /// Where the runs go: per run its result (summary and curve) and, for the tuned presets,
    /// its final and best policies; small enough to commit. A run already finished there with
    /// the same settings is not run again, so an interrupted report resumes.
    #[arg(long, default_value = "docs/report/runs")]
    pub runs: PathBuf,
    /// The report; its figures go to a `report/` folder beside it.
    #[arg(long, default_value = "docs/REPORT.md")]
    pub out: PathBuf,
    /// Runs in parallel (each on one thread).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Only these parts (the report then covers what has been run so far): q-learning, a2c,
    /// ppo, tuned (PPO), a2c-tuned, hardcore, fresh (both tuned presets on the fresh seeds
    /// 101-105, scored on the test block), fresh2 (tuned A2C as it is and across solvers on
    /// seeds 106-110, scored on the second test block).
    #[arg(long, value_delimiter = ',', value_parser = ["q-learning", "a2c", "ppo", "tuned", "a2c-tuned", "hardcore", "fresh", "fresh2"])]
    pub only: Option<Vec<String>>,
    /// Write the runs of the parts asked for to FILE as a plan (one JSON object per run) instead
    /// of running them: `run-job FILE --index N` runs one, `scripts/ray_sweep.py FILE` all of
    /// them on a Ray cluster; with `--plan` beside `--runs` (`RUNS/plan.jsonl`) the runs land
    /// where this command, run again without `--plan`, renders the report from them.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
}

/// One group of runs: an algorithm and preset over values of one parameter, × seeds.
struct Experiment {
    name: &'static str,
    part: &'static str,
    algo: Algo,
    preset: Preset,
    param: &'static str,
    values: Vec<f64>,
    /// Training seeds first_seed..first_seed + seeds.
    first_seed: u64,
    seeds: u64,
    /// The held-out evaluation's first seed (both envs).
    test_first_seed: u64,
    budget: Budget,
    eval_every: u64,
    hardcore: bool,
    /// Domain randomisation while training (evaluations are on the nominal env).
    randomize: Option<Randomization>,
}

/// The study's Table 1: seconds for 1000 iterations, per value.
const STUDY_SECONDS: [(Algo, f64, f64); 20] = [
    // The printed table says 248.1, a typo for the 284.1 s its log records (seed notes §5–6).
    (Algo::QLearning, 1e-4, 284.1),
    (Algo::QLearning, 1e-3, 340.3),
    (Algo::QLearning, 1e-2, 331.7),
    (Algo::QLearning, 0.1, 535.8),
    (Algo::QLearning, 0.3, 384.2),
    (Algo::QLearning, 0.5, 379.8),
    (Algo::QLearning, 0.7, 432.6),
    (Algo::QLearning, 0.9, 529.5),
    (Algo::A2c, 0.5, 5322.2),
    (Algo::A2c, 0.7, 5126.2),
    (Algo::A2c, 0.9, 5922.1),
    (Algo::A2c, 0.95, 5931.6),
    (Algo::A2c, 0.97, 5726.1),
    (Algo::A2c, 0.99, 5643.6),
    (Algo::Ppo, 0.5, 8845.2),
    (Algo::Ppo, 0.7, 8432.2),
    (Algo::Ppo, 0.9, 8537.2),
    (Algo::Ppo, 0.95, 8378.1),
    (Algo::Ppo, 0.97, 9365.2),
    (Algo::Ppo, 0.99, 10377.0),
];

/// The iteration at which the study reports "a reward of +300" (§5.2); none for the others.
const STUDY_300: [(Algo, f64, u64); 5] =
    [(Algo::A2c, 0.97, 20), (Algo::A2c, 0.99, 1), (Algo::Ppo, 0.5, 675), (Algo::Ppo, 0.7, 48), (Algo::Ppo, 0.9, 196)];

/// The fresh training seeds (first, count) and the test block's first seed. Seeds 1-3 trained
/// the tuned presets and 21-24 screened physics settings; 101-105 were kept for this.
const FRESH: (u64, u64, u64) = (101, 5, TEST_SEEDS);
/// The second fresh block, after the first (the A2C transfer screen, `docs/PHYSICS.md`): seeds
/// 106-110, scored on a second test block that nothing has looked at.
const FRESH2: (u64, u64, u64) = (106, 5, TEST_SEEDS + 100);

fn experiments(a: &ReportArgs) -> Vec<Experiment> {
    let q = a.quick;
    let lambda = |algo| match AlgoConfig::preset(algo, Preset::Tuned) {
        AlgoConfig::A2c(c) => c.lambda.to_string().parse().expect("a number"),
        AlgoConfig::Ppo(c) => c.lambda.to_string().parse().expect("a number"),
        AlgoConfig::QLearning(_) => f64::NAN,
    };
    // One fresh seed in a quick report.
    let fresh = if q { (FRESH.0, 1, FRESH.2) } else { FRESH };
    let fresh2 = if q { (FRESH2.0, 1, FRESH2.2) } else { FRESH2 };
    let paper = |name, part, algo, param, values: &[f64], iterations, eval_every| Experiment {
        name,
        part,
        algo,
        preset: Preset::Paper,
        param,
        values: values.to_vec(),
        first_seed: 1,
        seeds: a.seeds,
        test_first_seed: 0,
        budget: Budget::Iterations(if q { iterations } else { 1000 }),
        eval_every: if q { 1 } else { eval_every },
        hardcore: false,
        randomize: None,
    };
    let tuned = |name, part, algo, steps: u64, eval_every, hardcore, (first_seed, seeds, test_first_seed)| Experiment {
        randomize: None,
        name,
        part,
        algo,
        preset: Preset::Tuned,
        param: "lambda",
        values: vec![lambda(algo)],
        first_seed,
        seeds,
        test_first_seed,
        budget: Budget::Steps(if q { steps / 1000 } else { steps }),
        eval_every: if q { 1 } else { eval_every },
        hardcore,
    };
    vec![
        paper("q-learning-paper", "q-learning", Algo::QLearning, "alpha", &STUDY_ALPHAS, 3, 100),
        paper("a2c-paper", "a2c", Algo::A2c, "lambda", &STUDY_LAMBDAS, 2, 50),
        paper("ppo-paper", "ppo", Algo::Ppo, "lambda", &STUDY_LAMBDAS, 2, 50),
        // Periodic evaluation every ~100k env steps: 25 PPO iterations of 4096, 800 A2C ones of 128.
        tuned("ppo-tuned", "tuned", Algo::Ppo, 5_000_000, 25, false, (1, a.seeds, 0)),
        tuned("a2c-tuned", "a2c-tuned", Algo::A2c, 5_000_000, 800, false, (1, a.seeds, 0)),
        tuned("ppo-tuned-hardcore", "hardcore", Algo::Ppo, 5_000_000, 25, true, (1, 1, 0)),
        // The honest re-run (issue 13): seeds never used before, the test block nobody tuned on.
        // Tuned PPO trained across solvers, the setting under which the gait transferred in the
        // screen (docs/PHYSICS.md, Transfer); then both tuned presets as they are.
        Experiment {
            randomize: Some(Randomization::across_solvers()),
            ..tuned("ppo-tuned-fresh-solvers", "fresh", Algo::Ppo, 5_000_000, 25, false, fresh)
        },
        tuned("ppo-tuned-fresh", "fresh", Algo::Ppo, 5_000_000, 25, false, fresh),
        tuned("a2c-tuned-fresh", "fresh", Algo::A2c, 5_000_000, 800, false, fresh),
        // The second block: A2C, whose gaits transferred best in the first, trained across
        // solvers, which carried both A2C screening seeds to ~300 in Gymnasium; beside it the
        // plain preset on the same seeds as the control.
        Experiment {
            randomize: Some(Randomization::across_solvers()),
            ..tuned("a2c-tuned-fresh2-solvers", "fresh2", Algo::A2c, 5_000_000, 800, false, fresh2)
        },
        tuned("a2c-tuned-fresh2", "fresh2", Algo::A2c, 5_000_000, 800, false, fresh2),
    ]
}

/// Every experiment with its jobs; every configuration is validated before anything runs.
fn plan(a: &ReportArgs) -> Result<Vec<(Experiment, Vec<Job>)>, String> {
    let mut plan = Vec::new();
    for e in experiments(a) {
        let mut jobs = Vec::new();
        for &v in &e.values {
            let mut o = serde_json::Map::new();
            o.insert(e.param.to_string(), json!(v));
            if let Budget::Steps(s) = e.budget {
                o.insert("total_steps".into(), json!(s));
            }
            let config = AlgoConfig::from_preset(e.algo, e.preset, &serde_json::Value::Object(o))
                .map_err(|err| format!("{}: {err}", e.name))?;
            for seed in e.first_seed..e.first_seed + e.seeds {
                let name = format!("{}/{}={v}/seed{seed}", e.name, e.param);
                let dir = a.runs.join(&name);
                jobs.push(Job { value: v, seed, config: config.clone(), dir, name });
            }
        }
        plan.push((e, jobs));
    }
    Ok(plan)
}

pub fn report(a: ReportArgs) -> Result<(), String> {
    // Ctrl-C checkpoints the running runs and stops; the same command continues them.
    crate::cli::interrupts::catch_interrupts();
    let eval_episodes = if a.quick { 2 } else { 100 };
    let figures = a.out.parent().unwrap_or(Path::new(".")).join("report");
    let wanted = |e: &Experiment| a.only.as_ref().is_none_or(|o| o.iter().any(|p| p == e.part));
    let plan = plan(&a)?;
    let total: usize = plan.iter().filter(|(e, _)| wanted(e)).map(|(_, j)| j.len()).sum();
    let batch_of = |e: &Experiment| {
        let mut env = if e.hardcore { EnvConfig::hardcore() } else { EnvConfig::default() };
        env.physics.randomize = e.randomize.clone();
        Batch {
            env,
            preset: e.preset,
            budget: e.budget,
            eval_every: e.eval_every,
            eval_episodes,
            test_first_seed: e.test_first_seed,
            param: e.param,
            json: false,
            // Kept small enough to commit: no per-iteration metrics; policies only for the
            // tuned runs, whose best policy may be shipped.
            metrics: false,
            policies: e.preset == Preset::Tuned,
            checkpoint_every: 0,
            checkpoint_seconds: CHECKPOINT_SECONDS,
        }
    };
    // A part not asked for still enters the report if every one of its runs is already there,
    // of the same settings. One whose stored runs are of other settings (a preset changed since)
    // is left out and named, not run again behind the caller's `--only`.
    let mut kept = Vec::new();
    for (e, jobs) in plan {
        let batch = batch_of(&e);
        let finished = |j: &Job| batch::state(&j.planned(&batch), &j.dir) == batch::RunState::Finished;
        if wanted(&e) || jobs.iter().all(finished) {
            kept.push((e, jobs, batch));
        } else if jobs.iter().any(|j| j.dir.join(batch::RESULT_FILE).exists()) {
            eprintln!(
                "report: {} is left out: its stored runs are not all of the current settings (`--only {}` runs them again)",
                e.name, e.part
            );
        }
    }
    let (plan, batches): (Vec<(Experiment, Vec<Job>)>, Vec<Batch>) =
        kept.into_iter().map(|(e, jobs, batch)| ((e, jobs), batch)).unzip();
    let groups: Vec<(&[Job], &Batch)> = plan.iter().zip(&batches).map(|((_, j), b)| (j.as_slice(), b)).collect();
    if let Some(file) = &a.plan {
        let asked: Vec<(&[Job], &Batch)> =
            plan.iter().zip(&groups).filter(|((e, _), _)| wanted(e)).map(|(_, g)| *g).collect();
        return super::plan::write_for(file, &planned(&asked));
    }
    eprintln!(
        "report{}: {total} runs on {} threads, into {} (finished runs there are reused)",
        if a.quick { " --quick" } else { "" },
        a.threads,
        a.runs.display()
    );
    let mut done: Vec<(Experiment, Vec<SweepRun>)> = Vec::new();
    // Cached scores are read without the venv; only a score not taken yet needs it.
    let no_venv = gymnasium::unavailable();
    let mut gym_missing: Option<String> = None;
    let mut gym = GymScores::new();
    for (e, jobs) in &plan {
        eprintln!("{}: {} runs", e.name, jobs.len());
    }
    // One queue for every run, so no core idles while an experiment's last run finishes.
    let all_runs = run_groups(&groups, a.threads)?; // per experiment, sorted by value, then seed
    for (((e, jobs), batch), runs) in plan.into_iter().zip(&batches).zip(all_runs) {
        let dir = figures.join(e.name);
        fs::create_dir_all(&dir).map_err(|err| format!("{}: {err}", dir.display()))?;
        write_outputs(&dir, e.algo, e.preset.name(), e.param, &e.values, &runs, eval_episodes)?;
        if batch.policies {
            for job in &jobs {
                let (policy, cache) = gymnasium::best_policy_paths(&job.dir);
                if !policy.exists() {
                    continue;
                }
                let (first, hardcore) = (e.test_first_seed, e.hardcore);
                let s = match (gymnasium::cached(&policy, first, eval_episodes, hardcore, &cache)?, &no_venv) {
                    (Some(s), _) => s,
                    (None, Some(why)) => {
                        if gym_missing.is_none() {
                            eprintln!("report: Gymnasium scores not taken yet are skipped: {why}");
                        }
                        gym_missing = Some(why.clone());
                        continue;
                    }
                    (None, None) => {
                        eprintln!("{}: seed {}: scoring its best policy in Gymnasium's env", e.name, job.seed);
                        gymnasium::score(&policy, first, eval_episodes, hardcore, &cache)?
                    }
                };
                gym.insert((e.name, job.value.to_bits(), job.seed), s);
            }
        }
        done.push((e, runs));
    }
    let text = markdown::markdown(&a, &done, eval_episodes, &gym, gym_missing.as_deref());
    if let Some(parent) = a.out.parent() {
        fs::create_dir_all(parent).map_err(|err| format!("{}: {err}", parent.display()))?;
    }
    fs::write(&a.out, text).map_err(|err| format!("{}: {err}", a.out.display()))?;
    println!("wrote {} and its figures in {}", a.out.display(), figures.display());
    Ok(())
}
