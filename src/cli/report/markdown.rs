//! REPORT.md's text, one function per section, from the runs `report` gathered: what it says is
//! computed here; what was run is decided in the parent module.

mod findings;
mod fresh;

use std::fmt::Write as _;

use walker_lab::algo::{Algo, Preset};

use super::{Experiment, GymScores, ReportArgs, STUDY_300, STUDY_SECONDS};
use crate::cli::batch::SweepRun;
use crate::cli::batch_outputs::{ci95_half_width, mean_sd, symbol};
use crate::cli::gymnasium::GymScore;

/// Every experiment's name as `experiments()` lists them, to name the ones not run yet.
const EXPERIMENTS: [&str; 11] = [
    "q-learning-paper",
    "a2c-paper",
    "ppo-paper",
    "ppo-tuned",
    "a2c-tuned",
    "ppo-tuned-hardcore",
    "ppo-tuned-fresh-solvers",
    "ppo-tuned-fresh",
    "a2c-tuned-fresh",
    "a2c-tuned-fresh2-solvers",
    "a2c-tuned-fresh2",
];
/// The three that re-run the study with its settings: Figure 3, Table 1 and reaching 300.
const PAPER: [&str; 3] = ["q-learning-paper", "a2c-paper", "ppo-paper"];

/// What every section reads.
struct Report<'a> {
    args: &'a ReportArgs,
    /// The experiments run (or found) so far, each with its runs.
    done: &'a [(Experiment, Vec<SweepRun>)],
    eval_episodes: u64,
    /// The best policies' scores in Gymnasium's own env, and why there are none if so.
    gym: &'a GymScores,
    gym_missing: Option<&'a str>,
}

impl Report<'_> {
    fn find(&self, name: &str) -> Option<&(Experiment, Vec<SweepRun>)> {
        self.done.iter().find(|(e, _)| e.name == name)
    }

    /// The tuned presets' runs on seeds 1.. (scored on 0..n, the seeds they were tuned on).
    fn tuned(&self) -> Vec<&(Experiment, Vec<SweepRun>)> {
        self.done.iter().filter(|(e, _)| e.preset == Preset::Tuned && e.test_first_seed == 0).collect()
    }

    /// The honest re-run: fresh training seeds, scored on the test block.
    fn fresh(&self) -> Vec<&(Experiment, Vec<SweepRun>)> {
        self.done.iter().filter(|(e, _)| e.test_first_seed != 0).collect()
    }

    /// The run's best policy scored in Gymnasium's own env, if it was.
    fn gym_score(&self, e: &Experiment, r: &SweepRun) -> Option<&GymScore> {
        self.gym.get(&(e.name, r.value.to_bits(), r.summary.seed))
    }

    /// Whether that score solves the env (the core's rule).
    fn gym_solved(&self, e: &Experiment, r: &SweepRun) -> bool {
        self.gym_score(e, r).is_some_and(|g| walker_lab::algo::solved(g.episodes as usize, g.mean))
    }
}

/// The whole of REPORT.md.
pub(super) fn markdown(
    args: &ReportArgs,
    done: &[(Experiment, Vec<SweepRun>)],
    eval_episodes: u64,
    gym: &GymScores,
    gym_missing: Option<&str>,
) -> String {
    let doc = Report { args, done, eval_episodes, gym, gym_missing };
    let mut m = String::new();
    header(&mut m, &doc);
    figure_3(&mut m, &doc);
    table_1(&mut m, &doc);
    slow_runs(&mut m, &doc);
    reaching_300(&mut m, &doc);
    tuned_presets(&mut m, &doc);
    fresh::section(&mut m, &doc);
    findings::findings(&mut m, &doc);
    m
}

/// The title, how the report was made, and whether it is quick or partial.
fn header(w: &mut String, doc: &Report) {
    let (a, eval_episodes) = (doc.args, doc.eval_episodes);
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
    let missing: Vec<&str> = EXPERIMENTS.into_iter().filter(|n| doc.find(n).is_none()).collect();
    if !missing.is_empty() {
        let _ = writeln!(
            w,
            "> **Partial report.** Not run yet: {}. `walker-lab report` runs them and keeps what is \
             here.\n",
            missing.join(", ")
        );
    }
}

fn figure_3(w: &mut String, doc: &Report) {
    let _ = writeln!(w, "## Figure 3: reward per iteration\n");
    let _ = writeln!(
        w,
        "The study plots the best training episode of each iteration. Ours does too (left), as a \
         mean over seeds with a min–max band, and beside it the mean training episode of each \
         iteration, which is what the agent does on average.\n"
    );
    for name in PAPER {
        if let Some((e, _)) = doc.find(name) {
            let _ = writeln!(w, "**{} (`paper`)**\n", e.algo.name());
            if e.algo == Algo::QLearning {
                let _ = writeln!(w, "![{name}](report/{name}/sweep.svg)\n");
            } else {
                let _ = writeln!(w, "![{name}](report/{name}/sweep.svg) ![{name}](report/{name}/sweep_mean.svg)\n");
            }
        }
    }
}

fn table_1(w: &mut String, doc: &Report) {
    let _ = writeln!(w, "## Table 1: seconds per 1000 iterations\n");
    let _ = writeln!(
        w,
        "The study's times are wall clock around each λ's (or α's) loop, including a `savefig` every \
         iteration, pickling every 100 and printing; its A2C and PPO rows look hand-edited, and \
         its α = 1e-4 entry (248.1) is a typo for the logged 284.1 s, which the column uses \
         (`seed_code_notes.md` §5–6). Ours \
         are collection and updates only, one core per run (two runs share the machine's two \
         cores). Q-learning's iteration is an episode; A2C's and PPO's is at least 2048 env steps \
         of whole episodes and an update, as in the study's code.\n"
    );
    let _ = writeln!(w, "| algorithm | value | the study (s) | ours (s, mean ± sd over seeds) | faster by |");
    let _ = writeln!(w, "|---|---|---|---|---|");
    for name in PAPER {
        let Some((e, runs)) = doc.find(name) else { continue };
        let symbol = symbol(e.param);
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
}

/// Table 1's footnote.
fn slow_runs(w: &mut String, doc: &Report) {
    // A run far slower than its experiment's others is named, not averaged away.
    let mut slow = Vec::new();
    for name in PAPER {
        let Some((e, runs)) = doc.find(name) else { continue };
        let sps = |r: &SweepRun| r.summary.env_steps as f64 / r.summary.train_seconds.max(1e-9);
        let mut all: Vec<f64> = runs.iter().map(sps).collect();
        all.sort_by(f64::total_cmp);
        let Some(&median) = all.get(all.len() / 2) else { continue };
        let symbol = symbol(e.param);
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
}

fn reaching_300(w: &mut String, doc: &Report) {
    let _ = writeln!(w, "\n## When was 300 first reached?\n");
    let _ = writeln!(
        w,
        "The study's rule: the first iteration whose *best* training episode scored ≥ 300 (and, in \
         its code, after the networks of every earlier λ). Gymnasium's rule (solved): the mean of \
         100 deterministic episodes ≥ 300, here checked every few iterations on selection seeds. \
         Per seed, in order; the final policy's evaluation on held-out seeds last: the mean over \
         seeds ± the half-width of a 95% t-interval, then each seed's.\n"
    );
    let _ = writeln!(
        w,
        "| algorithm | value | the study | ours, study's rule | ours, Gymnasium's rule | final evaluation: mean ± 95% over seeds (each seed) |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|");
    for name in PAPER {
        let Some((e, runs)) = doc.find(name) else { continue };
        let symbol = symbol(e.param);
        for &v in &e.values {
            let group: Vec<&SweepRun> = runs.iter().filter(|r| r.value == v).collect();
            let study = STUDY_300.iter().find(|s| s.0 == e.algo && s.1 == v).map(|s| s.2);
            let evals: Vec<f64> = group.iter().map(|r| eval_mean(r)).collect();
            let each: Vec<String> = evals.iter().map(|x| format!("{x:.1}")).collect();
            let (em, ci) = (mean_sd(&evals).0, ci95_half_width(&evals));
            let _ = writeln!(
                w,
                "| {} | {symbol} = {v} | {} | {} | {} | {em:.1} ± {ci:.1} ({}) |",
                e.algo.name(),
                study.map_or("never".into(), |i| format!("iteration {i}")),
                firsts(&group, |r| r.summary.first_iteration_max_300),
                firsts(&group, |r| r.summary.first_iteration_eval_300),
                each.join(", ")
            );
        }
    }
}

fn tuned_presets(w: &mut String, doc: &Report) {
    let tuned = doc.tuned();
    if !tuned.is_empty() {
        let _ = writeln!(w, "\n## The tuned presets: solving\n");
        let _ = writeln!(
            w,
            "Each seed's run keeps the policy with the best periodic evaluation (on selection seeds \
             1,000,000 onwards); that policy and the final one are then evaluated on the held-out \
             seeds 0–{}. Solved = mean ≥ 300 over 100 held-out episodes. The best policy is also \
             scored on the same seeds in Gymnasium's own Box2D env (`scripts/gymnasium_eval.py`){}.\n",
            doc.eval_episodes - 1,
            doc.gym_missing.map_or(String::new(), |why| format!(" (those not taken yet are missing: {why})"))
        );
        let _ = writeln!(
            w,
            "| run | seed | env steps | training s | first evaluation ≥ 300 (steps, s) | best policy taken at (steps, s) | best policy: held-out mean ± sd, ≥ 300, fell | solved | best policy in Gymnasium's env: mean ± sd, ≥ 300, fell | final policy: held-out mean |"
        );
        let _ = writeln!(w, "|---|---|---|---|---|---|---|---|---|---|");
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
                    "| {}{} | {} | {} | {:.0} | {first} | {taken} | {} | {} | {} | {:.1} |",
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
                    doc.gym_score(e, r).map_or("—".into(), |g| format!(
                        "{:.1} ± {:.1}, {:.0}%, {:.0}%",
                        g.mean,
                        g.std,
                        100.0 * g.share_300,
                        100.0 * g.share_fell
                    )),
                    eval_mean(r)
                );
            }
        }
    }
}

fn firsts(runs: &[&SweepRun], f: impl Fn(&SweepRun) -> Option<u64>) -> String {
    runs.iter().map(|r| f(r).map_or("never".into(), |i| i.to_string())).collect::<Vec<_>>().join(", ")
}

fn per_1000(r: &SweepRun) -> f64 {
    r.summary.train_seconds * 1000.0 / r.summary.iterations.max(1) as f64
}

fn eval_mean(r: &SweepRun) -> f64 {
    r.summary.eval.as_ref().map_or(f64::NAN, |e| e.mean)
}
