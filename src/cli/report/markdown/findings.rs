//! REPORT.md's findings: what agrees with the study and what does not, and what the seeds can
//! tell apart among the λ values.

use std::fmt::Write as _;

use super::{eval_mean, fresh, Experiment, Report, STUDY_300};
use crate::cli::batch::SweepRun;
use crate::cli::batch_outputs::{ci95_half_width, mean_sd};

/// What agrees with the study and what does not, from the numbers above.
pub(super) fn findings(w: &mut String, doc: &Report) {
    let _ = writeln!(w, "\n## What agrees with the study, what does not, and why\n");
    if let Some((_, runs)) = doc.find("q-learning-paper") {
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
        if let Some((e, runs)) = doc.find(name) {
            lambda_finding(w, e, runs);
        }
    }
    let lambda_parts = doc.find("a2c-paper").is_some() || doc.find("ppo-paper").is_some();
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
    let tuned = doc.tuned();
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
    for (e, runs) in doc.fresh() {
        let gym_ok = |r: &SweepRun| doc.gym_solved(e, r);
        let port_ok = |r: &SweepRun| r.summary.best.as_ref().is_some_and(|b| b.solved);
        let _ = writeln!(
            w,
            "- **Fresh seeds {}–{}, {}.** On the untouched test block, the chosen policy solves our \
             port on {} of {n} seeds, Gymnasium's Box2D env on {} and both on {}.",
            e.first_seed,
            e.first_seed + e.seeds - 1,
            fresh::label(e),
            count(runs, port_ok),
            count(runs, gym_ok),
            count(runs, |r| port_ok(r) && gym_ok(r)),
            n = runs.len()
        );
    }
}

/// A2C's or PPO's finding: where 300 was reached by each rule, and the best and worst λ.
fn lambda_finding(w: &mut String, e: &Experiment, runs: &[SweepRun]) {
    let evals = |v: f64| -> Vec<f64> { runs.iter().filter(|r| r.value == v).map(eval_mean).collect() };
    let by_lambda: Vec<(f64, f64)> = e.values.iter().map(|&v| (v, mean_sd(&evals(v)).0)).collect();
    let best = by_lambda.iter().cloned().fold((f64::NAN, f64::NEG_INFINITY), |b, x| if x.1 > b.1 { x } else { b });
    let worst = by_lambda.iter().cloned().fold((f64::NAN, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    let study_claims: Vec<String> =
        STUDY_300.iter().filter(|s| s.0 == e.algo).map(|s| format!("λ {} at iteration {}", s.1, s.2)).collect();
    let study_values: Vec<f64> = STUDY_300.iter().filter(|s| s.0 == e.algo).map(|s| s.1).collect();
    // The λ values where at least one seed met the study's rule, with the iterations.
    let ours: Vec<(f64, Vec<u64>)> = e
        .values
        .iter()
        .map(|&v| (v, runs.iter().filter(|r| r.value == v).filter_map(|r| r.summary.first_iteration_max_300).collect()))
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
    // What the seeds can tell apart: the λ values whose 95% interval lies wholly below the
    // best λ's, and the ones whose interval overlaps it.
    let interval = |v: f64| {
        let xs = evals(v);
        let (m, h) = (mean_sd(&xs).0, ci95_half_width(&xs));
        (m - h, m + h)
    };
    let (best_lo, _) = interval(best.0);
    let (below, overlap): (Vec<f64>, Vec<f64>) =
        e.values.iter().copied().filter(|&v| v != best.0).partition(|&v| interval(v).1 < best_lo);
    let list = |vs: &[f64]| vs.iter().map(|v| format!("λ {v}")).collect::<Vec<_>>().join(", ");
    let seeds = runs.iter().filter(|r| r.value == best.0).count();
    let (lo, hi) = interval(best.0);
    let verdict = if below.is_empty() {
        format!("overlaps every other λ's: {seeds} seeds cannot order the λ values")
    } else if overlap.is_empty() {
        format!("lies wholly above every other λ's: λ {} is better than each of them", best.0)
    } else {
        format!(
            "lies wholly above those of {} and overlaps those of {}: the sweep supports \"λ {} beats {}\", \
             not an order among λ {} and {}",
            list(&below),
            list(&overlap),
            best.0,
            list(&below),
            best.0,
            list(&overlap)
        )
    };
    let _ = writeln!(
        w,
        "  With {seeds} seeds per λ, the 95% interval of λ {}'s mean final evaluation ({lo:.1} to {hi:.1}) {verdict}.",
        best.0
    );
}

fn count(runs: &[SweepRun], f: impl Fn(&SweepRun) -> bool) -> usize {
    runs.iter().filter(|r| f(r)).count()
}

/// The mean return of the last 100 training episodes (Q-learning's curve is one point per episode).
fn last_100(r: &SweepRun) -> f64 {
    let ys: Vec<f64> = r.curve.iter().rev().take(100).filter_map(|c| c.2).collect();
    ys.iter().sum::<f64>() / ys.len().max(1) as f64
}
