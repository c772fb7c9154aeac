//! `report`: the study's experiments re-run properly, and `docs/REPORT.md` written from the
//! results. The `paper` presets over the study's values — Q-learning's eight α (1000 episodes),
//! A2C's and PPO's six λ (1000 iterations) — then the `tuned` presets on their full budgets and
//! tuned PPO on hardcore terrain; every run a fresh agent, several seeds, periodic deterministic
//! evaluations on selection seeds, the final and best policies scored on held-out seeds.
//! Runs are resumable (see `batch::run_jobs`); `--quick` runs the same pipeline on a tiny
//! budget, which a test does so the report cannot rot.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;
use walker_lab::algo::{Algo, AlgoConfig, Preset};
use walker_lab::env::EnvConfig;

use super::batch::{mean_sd, run_jobs, write_outputs, Batch, Job, SweepRun, STUDY_ALPHAS, STUDY_LAMBDAS};
use super::run::Budget;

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
    /// ppo, tuned (PPO), a2c-tuned, hardcore.
    #[arg(long, value_delimiter = ',', value_parser = ["q-learning", "a2c", "ppo", "tuned", "a2c-tuned", "hardcore"])]
    pub only: Option<Vec<String>>,
}

/// One group of runs: an algorithm and preset over values of one parameter, × seeds.
struct Experiment {
    name: &'static str,
    part: &'static str,
    algo: Algo,
    preset: Preset,
    param: &'static str,
    values: Vec<f64>,
    seeds: u64,
    budget: Budget,
    eval_every: u64,
    hardcore: bool,
}

/// The study's Table 1: seconds for 1000 iterations, per value.
const STUDY_SECONDS: [(Algo, f64, f64); 20] = [
    (Algo::QLearning, 1e-4, 248.1),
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

fn experiments(a: &ReportArgs) -> Vec<Experiment> {
    let q = a.quick;
    let lambda = |algo| match AlgoConfig::preset(algo, Preset::Tuned) {
        AlgoConfig::A2c(c) => c.lambda.to_string().parse().expect("a number"),
        AlgoConfig::Ppo(c) => c.lambda.to_string().parse().expect("a number"),
        AlgoConfig::QLearning(_) => f64::NAN,
    };
    let paper = |name, part, algo, param, values: &[f64], iterations, eval_every| Experiment {
        name,
        part,
        algo,
        preset: Preset::Paper,
        param,
        values: values.to_vec(),
        seeds: a.seeds,
        budget: Budget::Iterations(if q { iterations } else { 1000 }),
        eval_every: if q { 1 } else { eval_every },
        hardcore: false,
    };
    let tuned = |name, part, algo, steps: u64, eval_every, hardcore, seeds| Experiment {
        name,
        part,
        algo,
        preset: Preset::Tuned,
        param: "lambda",
        values: vec![lambda(algo)],
        seeds,
        budget: Budget::Steps(if q { steps / 1000 } else { steps }),
        eval_every: if q { 1 } else { eval_every },
        hardcore,
    };
    vec![
        paper("q-learning-paper", "q-learning", Algo::QLearning, "alpha", &STUDY_ALPHAS, 3, 100),
        paper("a2c-paper", "a2c", Algo::A2c, "lambda", &STUDY_LAMBDAS, 2, 50),
        paper("ppo-paper", "ppo", Algo::Ppo, "lambda", &STUDY_LAMBDAS, 2, 50),
        // Periodic evaluation every ~100k env steps: 25 PPO iterations of 4096, 800 A2C ones of 128.
        tuned("ppo-tuned", "tuned", Algo::Ppo, 5_000_000, 25, false, a.seeds),
        tuned("a2c-tuned", "a2c-tuned", Algo::A2c, 5_000_000, 800, false, a.seeds),
        tuned("ppo-tuned-hardcore", "hardcore", Algo::Ppo, 5_000_000, 25, true, 1),
    ]
}

pub fn report(a: ReportArgs) -> Result<(), String> {
    let eval_episodes = if a.quick { 2 } else { 100 };
    let figures = a.out.parent().unwrap_or(Path::new(".")).join("report");
    let wanted = |e: &Experiment| a.only.as_ref().is_none_or(|o| o.iter().any(|p| p == e.part));
    // Every configuration is validated before anything runs.
    let mut plan = Vec::new();
    for e in experiments(&a) {
        let mut jobs = Vec::new();
        for &v in &e.values {
            let mut o = serde_json::Map::new();
            o.insert(e.param.to_string(), json!(v));
            if let Budget::Steps(s) = e.budget {
                o.insert("total_steps".into(), json!(s));
            }
            let config = AlgoConfig::from_preset(e.algo, e.preset, &serde_json::Value::Object(o))
                .map_err(|err| format!("{}: {err}", e.name))?;
            for seed in 1..=e.seeds {
                let dir = a.runs.join(e.name).join(format!("{}={v}", e.param)).join(format!("seed{seed}"));
                jobs.push(Job { value: v, seed, config: config.clone(), dir });
            }
        }
        plan.push((e, jobs));
    }
    let total: usize = plan.iter().filter(|(e, _)| wanted(e)).map(|(_, j)| j.len()).sum();
    eprintln!(
        "report{}: {total} runs on {} threads, into {} (finished runs there are reused)",
        if a.quick { " --quick" } else { "" },
        a.threads,
        a.runs.display()
    );
    let mut done: Vec<(Experiment, Vec<SweepRun>)> = Vec::new();
    for (e, jobs) in plan {
        // A part not asked for still enters the report if its runs are already there.
        let have_all = jobs.iter().all(|j| j.dir.join("result.json").exists());
        if !wanted(&e) && !have_all {
            continue;
        }
        let env = if e.hardcore { EnvConfig::hardcore() } else { EnvConfig::default() };
        let batch = Batch {
            env,
            preset: e.preset,
            budget: e.budget,
            eval_every: e.eval_every,
            eval_episodes,
            param: e.param,
            json: false,
            // Kept small enough to commit: no per-iteration metrics; policies only for the
            // tuned runs (64-64 networks), whose best policy may be shipped.
            metrics: false,
            policies: e.preset == Preset::Tuned,
        };
        eprintln!("{}: {} runs", e.name, jobs.len());
        let mut runs = run_jobs(&jobs, &batch, a.threads)?;
        runs.sort_by(|x, y| x.value.total_cmp(&y.value).then(x.summary.seed.cmp(&y.summary.seed)));
        let dir = figures.join(e.name);
        fs::create_dir_all(&dir).map_err(|err| format!("{}: {err}", dir.display()))?;
        write_outputs(&dir, e.algo, e.preset.name(), e.param, &e.values, &runs, eval_episodes)?;
        done.push((e, runs));
    }
    let text = markdown(&a, &done, eval_episodes);
    if let Some(parent) = a.out.parent() {
        fs::create_dir_all(parent).map_err(|err| format!("{}: {err}", parent.display()))?;
    }
    fs::write(&a.out, text).map_err(|err| format!("{}: {err}", a.out.display()))?;
    println!("wrote {} and its figures in {}", a.out.display(), figures.display());
    Ok(())
}

fn firsts(runs: &[&SweepRun], f: impl Fn(&SweepRun) -> Option<u64>) -> String {
    runs.iter().map(|r| f(r).map_or("never".into(), |i| i.to_string())).collect::<Vec<_>>().join(", ")
}

fn count(runs: &[SweepRun], f: impl Fn(&SweepRun) -> bool) -> usize {
    runs.iter().filter(|r| f(r)).count()
}

fn per_1000(r: &SweepRun) -> f64 {
    r.summary.train_seconds * 1000.0 / r.summary.iterations.max(1) as f64
}

fn eval_mean(r: &SweepRun) -> f64 {
    r.summary.eval.as_ref().map_or(f64::NAN, |e| e.mean)
}

/// The mean return of the last 100 training episodes (Q-learning's curve is one point per episode).
fn last_100(r: &SweepRun) -> f64 {
    let ys: Vec<f64> = r.curve.iter().rev().take(100).filter_map(|c| c.2).collect();
    ys.iter().sum::<f64>() / ys.len().max(1) as f64
}

fn markdown(a: &ReportArgs, done: &[(Experiment, Vec<SweepRun>)], eval_episodes: u64) -> String {
    let mut m = String::new();
    let w = &mut m;
    let mode = if a.quick { " --quick" } else { "" };
    let _ = writeln!(w, "# The study, re-run\n");
    let _ = writeln!(
        w,
        "Written by `walker-lab report{mode}` from the runs in `{}`: the study's experiments with its \
         settings (the `paper` presets), a **fresh agent for every run**, {} seeds per value, training \
         times of collection and updates only, and deterministic evaluations of {eval_episodes} episodes \
         on seeds never used in training. Reproduce with `cargo build --release && \
         ./target/release/walker-lab report{mode}` (resumable; see `--help`).\n",
        a.runs.display(),
        a.seeds
    );
    if a.quick {
        let _ = writeln!(
            w,
            "> **This is a `--quick` report**: a few iterations per run and {eval_episodes} evaluation \
             episodes, to test the pipeline. Its numbers mean nothing.\n"
        );
    }
    let find = |name: &str| done.iter().find(|(e, _)| e.name == name);
    let missing: Vec<&str> =
        ["q-learning-paper", "a2c-paper", "ppo-paper", "ppo-tuned", "a2c-tuned", "ppo-tuned-hardcore"]
            .into_iter()
            .filter(|n| find(n).is_none())
            .collect();
    if !missing.is_empty() {
        let _ = writeln!(
            w,
            "> **Partial report.** Not run yet: {}. `walker-lab report` runs them and keeps what is \
             here.\n",
            missing.join(", ")
        );
    }

    // Figure 3.
    let _ = writeln!(w, "## Figure 3: reward per iteration\n");
    let _ = writeln!(
        w,
        "The study plots the best training episode of each iteration. Ours does too (left), as a \
         mean over seeds with a min–max band, and beside it the mean training episode of each \
         iteration, which is what the agent does on average.\n"
    );
    for name in ["q-learning-paper", "a2c-paper", "ppo-paper"] {
        if let Some((e, _)) = find(name) {
            let _ = writeln!(w, "**{} (`paper`)**\n", e.algo.name());
            if e.algo == Algo::QLearning {
                let _ = writeln!(w, "![{name}](report/{name}/sweep.svg)\n");
            } else {
                let _ = writeln!(w, "![{name}](report/{name}/sweep.svg) ![{name}](report/{name}/sweep_mean.svg)\n");
            }
        }
    }

    // Table 1.
    let _ = writeln!(w, "## Table 1: seconds per 1000 iterations\n");
    let _ = writeln!(
        w,
        "The study's times are wall clock around each λ's (or α's) loop, including a `savefig` every \
         iteration, pickling every 100 and printing; its A2C and PPO rows look hand-edited, and \
         its α = 1e-4 entry is a typo for the logged 284.1 s (`seed_code_notes.md` §5–6). Ours \
         are collection and updates only, one core per run (two runs share the machine's two \
         cores). Q-learning's iteration is an episode; A2C's and PPO's is at least 2048 env steps \
         of whole episodes and an update, as in the study's code.\n"
    );
    let _ = writeln!(w, "| algorithm | value | the study (s) | ours (s, mean ± sd over seeds) | faster by |");
    let _ = writeln!(w, "|---|---|---|---|---|");
    for name in ["q-learning-paper", "a2c-paper", "ppo-paper"] {
        let Some((e, runs)) = find(name) else { continue };
        let symbol = if e.param == "alpha" { "α" } else { "λ" };
        for &v in &e.values {
            let group: Vec<&SweepRun> = runs.iter().filter(|r| r.value == v).collect();
            let (t, sd) = mean_sd(&group.iter().map(|r| per_1000(r)).collect::<Vec<_>>());
            let study = STUDY_SECONDS.iter().find(|s| s.0 == e.algo && s.1 == v).map(|s| s.2);
            let _ = writeln!(
                w,
                "| {} | {symbol} = {v} | {} | {t:.1} ± {sd:.1} | {} |",
                e.algo.name(),
                study.map_or("—".into(), |s| format!("{s:.1}")),
                study.map_or("—".into(), |s| format!("{:.0}×", s / t.max(1e-9)))
            );
        }
    }
    // A run far slower than its experiment's others is named, not averaged away.
    let mut slow = Vec::new();
    for name in ["q-learning-paper", "a2c-paper", "ppo-paper"] {
        let Some((e, runs)) = find(name) else { continue };
        let sps = |r: &SweepRun| r.summary.env_steps as f64 / r.summary.train_seconds.max(1e-9);
        let mut all: Vec<f64> = runs.iter().map(sps).collect();
        all.sort_by(f64::total_cmp);
        let Some(&median) = all.get(all.len() / 2) else { continue };
        let symbol = if e.param == "alpha" { "α" } else { "λ" };
        for r in runs.iter().filter(|r| sps(r) < 0.5 * median) {
            slow.push(format!(
                "{} {symbol} = {}, seed {}: {:.0} env steps/s against the experiment's median {median:.0}",
                e.algo.name(),
                r.value,
                r.summary.seed,
                sps(r)
            ));
        }
    }
    if !slow.is_empty() {
        let _ = writeln!(
            w,
            "\nSlower than half its experiment's median speed, and included in the means above: {}.",
            slow.join("; ")
        );
    }

    // Reaching 300.
    let _ = writeln!(w, "\n## When was 300 first reached?\n");
    let _ = writeln!(
        w,
        "The study's rule: the first iteration whose *best* training episode scored ≥ 300 (and, in \
         its code, after the networks of every earlier λ). Gymnasium's rule (solved): the mean of \
         100 deterministic episodes ≥ 300, here checked every few iterations on selection seeds. \
         Per seed, in order; the final policy's evaluation on held-out seeds last.\n"
    );
    let _ = writeln!(
        w,
        "| algorithm | value | the study | ours, study's rule | ours, Gymnasium's rule | final evaluation, mean ± sd over seeds |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|");
    for name in ["q-learning-paper", "a2c-paper", "ppo-paper"] {
        let Some((e, runs)) = find(name) else { continue };
        let symbol = if e.param == "alpha" { "α" } else { "λ" };
        for &v in &e.values {
            let group: Vec<&SweepRun> = runs.iter().filter(|r| r.value == v).collect();
            let study = STUDY_300.iter().find(|s| s.0 == e.algo && s.1 == v).map(|s| s.2);
            let (em, esd) = mean_sd(&group.iter().map(|r| eval_mean(r)).collect::<Vec<_>>());
            let _ = writeln!(
                w,
                "| {} | {symbol} = {v} | {} | {} | {} | {em:.1} ± {esd:.1} |",
                e.algo.name(),
                study.map_or("never".into(), |i| format!("iteration {i}")),
                firsts(&group, |r| r.summary.first_iteration_max_300),
                firsts(&group, |r| r.summary.first_iteration_eval_300)
            );
        }
    }

    // The tuned presets.
    let tuned: Vec<&(Experiment, Vec<SweepRun>)> = done.iter().filter(|(e, _)| e.preset == Preset::Tuned).collect();
    if !tuned.is_empty() {
        let _ = writeln!(w, "\n## The tuned presets: solving\n");
        let _ = writeln!(
            w,
            "Each seed's run keeps the policy with the best periodic evaluation (on selection seeds \
             1,000,000 onwards); that policy and the final one are then evaluated on the held-out \
             seeds 0–{}. Solved = mean ≥ 300 over 100 held-out episodes.\n",
            eval_episodes - 1
        );
        let _ = writeln!(
            w,
            "| run | seed | env steps | training s | first evaluation ≥ 300 (steps, s) | best policy taken at (steps, s) | best policy: held-out mean ± sd, ≥ 300, fell | solved | final policy: held-out mean |"
        );
        let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|");
        for (e, runs) in &tuned {
            for r in runs {
                let s = &r.summary;
                let first = match (s.first_eval_300_steps, s.first_eval_300_seconds) {
                    (Some(st), Some(sec)) => format!("{st}, {sec:.0}"),
                    _ => "never".into(),
                };
                let best = s.best.as_ref().and_then(|b| b.eval.as_ref().map(|ev| (b, ev)));
                let taken =
                    best.map_or("—".into(), |(b, _)| format!("{}, {:.0}", b.at.global_step, b.at.train_seconds));
                let _ = writeln!(
                    w,
                    "| {}{} | {} | {} | {:.0} | {first} | {taken} | {} | {} | {:.1} |",
                    e.algo.name(),
                    if e.hardcore { " (hardcore)" } else { "" },
                    s.seed,
                    s.env_steps,
                    s.train_seconds,
                    best.map_or("—".into(), |(_, ev)| format!(
                        "{:.1} ± {:.1}, {:.0}%, {:.0}%",
                        ev.mean,
                        ev.std,
                        100.0 * ev.share_300,
                        100.0 * ev.share_fell
                    )),
                    if best.is_some_and(|(b, _)| b.solved) { "**yes**" } else { "no" },
                    eval_mean(r)
                );
            }
        }
    }

    // Findings, from the numbers above.
    let _ = writeln!(w, "\n## What agrees with the study, what does not, and why\n");
    if let Some((_, runs)) = find("q-learning-paper") {
        let l: Vec<f64> = runs.iter().map(last_100).collect();
        let (lo, hi) = l.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let _ = writeln!(
            w,
            "- **Q-learning agrees.** The study saw returns oscillating around −100…−130 for every α. \
             Ours, with its bugs fixed (one action per step, no bootstrap from terminal states, \
             indices clipped), averages {lo:.1} to {hi:.1} over the last 100 episodes across α and \
             seeds; {} of {} runs ever had a training episode ≥ 300. With 14 features in 20 bins and \
             10⁴ actions, 1000 episodes visit each (state, action) pair about once: the table \
             cannot learn from that.",
            count(runs, |r| r.summary.first_iteration_max_300.is_some()),
            runs.len()
        );
    }
    for name in ["a2c-paper", "ppo-paper"] {
        let Some((e, runs)) = find(name) else { continue };
        let by_lambda: Vec<(f64, f64)> = e
            .values
            .iter()
            .map(|&v| {
                let g: Vec<f64> = runs.iter().filter(|r| r.value == v).map(eval_mean).collect();
                (v, mean_sd(&g).0)
            })
            .collect();
        let best = by_lambda.iter().cloned().fold((f64::NAN, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
        let worst = by_lambda.iter().cloned().fold((f64::NAN, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        let study_claims: Vec<String> =
            STUDY_300.iter().filter(|s| s.0 == e.algo).map(|s| format!("λ {} at iteration {}", s.1, s.2)).collect();
        let study_values: Vec<f64> = STUDY_300.iter().filter(|s| s.0 == e.algo).map(|s| s.1).collect();
        // The λ values where at least one seed met the study's rule, with the iterations.
        let ours: Vec<(f64, Vec<u64>)> = e
            .values
            .iter()
            .map(|&v| {
                (v, runs.iter().filter(|r| r.value == v).filter_map(|r| r.summary.first_iteration_max_300).collect())
            })
            .filter(|(_, its): &(f64, Vec<u64>)| !its.is_empty())
            .collect();
        let ours_values: Vec<f64> = ours.iter().map(|(v, _)| *v).collect();
        let which = if ours.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = ours
                .iter()
                .map(|(v, its)| {
                    let its: Vec<String> = its.iter().map(|i| i.to_string()).collect();
                    format!("λ {v} (iterations {})", its.join(", "))
                })
                .collect();
            let same = if ours_values == study_values { ": the same λ values as the study's" } else { "" };
            format!(" — {}{same}", list.join(", "))
        };
        let eval_300 = count(runs, |r| r.summary.first_iteration_eval_300.is_some());
        let _ = writeln!(
            w,
            "- **{} (`paper`)**: the study reports 300 for {}. With a fresh agent per run, {} of {} runs \
             had a training episode ≥ 300 (the study's rule){which}; {eval_300} of {} met Gymnasium's \
             rule at some periodic evaluation. By final evaluation the best λ is {} ({:.1}) and the \
             worst {} ({:.1}).",
            e.algo.name(),
            study_claims.join(", "),
            count(runs, |r| r.summary.first_iteration_max_300.is_some()),
            runs.len(),
            runs.len(),
            best.0,
            best.1,
            worst.0,
            worst.1
        );
    }
    let lambda_parts = find("a2c-paper").is_some() || find("ppo-paper").is_some();
    if lambda_parts {
        let _ = writeln!(
            w,
            "- **Why the study's early 300s do not reproduce.** Its code trained λ = 0.5, 0.7, … in one \
         process and carried the networks, optimisers and normaliser from each λ to the next, so \
         λ = 0.99 started from 5000 iterations of training: its \"300 at iteration 1\" measures \
         the earlier runs. And the best episode of an iteration is a maximum over several episodes \
         of a stochastic policy: it crosses 300 long before the policy does on average.\n\
         - **Truncation.** The study treated the 1600-step time limit as a fall (no bootstrap from \
         the last state); ours bootstraps from V(s_T) at a truncation and only a fall ends the \
         return. A policy that stands still until the limit is valued correctly here."
        );
    }
    let _ = writeln!(
        w,
        "- **Time.** Table 1's ratios. Part of the gap is what the study timed (plots saved every \
         iteration, float64 PyTorch, Python's Box2D env); the rest is a Rust env and MLP on one \
         core. Our times are only comparable when the machine runs nothing else."
    );
    if !tuned.is_empty() {
        let all: Vec<&SweepRun> = tuned.iter().filter(|(e, _)| !e.hardcore).flat_map(|(_, r)| r.iter()).collect();
        let solved = all.iter().filter(|r| r.summary.best.as_ref().is_some_and(|b| b.solved)).count();
        let _ = writeln!(
            w,
            "- **Solving.** {solved} of {} tuned runs on normal terrain produced a policy that is \
             solved on held-out seeds (table above).",
            all.len()
        );
    }
    m
}
