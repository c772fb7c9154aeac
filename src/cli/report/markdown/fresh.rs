//! REPORT.md's honest re-run: the tuned presets trained again on fresh seeds and scored once on
//! the untouched test block, in our port and in Gymnasium's own env.

use std::fmt::Write as _;

use super::{Experiment, Report};
use crate::cli::batch_outputs::{ci95_half_width, mean_sd};

/// The tuned presets re-run on fresh seeds and scored on the untouched test block in both envs:
/// per seed, then over seeds with 95% intervals, the share solved and the time to solve.
pub(super) fn section(w: &mut String, doc: &Report) {
    let fresh = doc.fresh();
    if fresh.is_empty() {
        return;
    }
    let _ = writeln!(w, "\n## The honest re-run: fresh seeds, an untouched test block\n");
    let _ = writeln!(
        w,
        "The tuned presets were chosen on seed 1 by scores on seeds 0–99, so the table above \
         mixes tuning and testing. Here they are trained again on blocks of seeds never used \
         before, some *across solvers* (`randomize.solvers` = `{}`: rapier's 4 × 12 and a \
         Box2D-like single coarse step, one drawn per episode; `docs/PHYSICS.md`, *Transfer*). \
         Each run's best policy is chosen on the selection seeds (1,000,000 onwards) of the \
         nominal port as before, and that policy is scored once on a test block that nothing \
         looked at while the presets and the physics were tuned, in our port and in Gymnasium's \
         own Box2D env{}. *Taken at* is where the chosen policy was saved: env steps, training \
         seconds (collection and updates, one core) and, apart, the periodic evaluations' \
         seconds up to then.",
        serde_json::to_string(&walker_lab::env::Randomization::across_solvers().solvers).expect("json"),
        doc.gym_missing.map_or(String::new(), |why| format!(" (Gymnasium scores not taken yet are missing: {why})"))
    );
    // One block per (training seeds, test block), in the order they were run.
    let mut blocks: Vec<(u64, u64)> = fresh.iter().map(|(e, _)| (e.first_seed, e.test_first_seed)).collect();
    blocks.sort();
    blocks.dedup();
    for (i, &(first_seed, test_first)) in blocks.iter().enumerate() {
        let in_block: Vec<_> = fresh
            .iter()
            .copied()
            .filter(|(e, _)| (e.first_seed, e.test_first_seed) == (first_seed, test_first))
            .collect();
        block(w, doc, i, &in_block);
    }
}

/// Why each block was run, by its place in the order.
const BLOCK_NOTES: [&str; 2] = [
    "The first block: both tuned presets as they are, and tuned PPO across solvers, the setting \
     under which PPO's gait transferred in the screen.",
    "The second block, chosen after the first block's runs of 2026-12-18 (the tuned presets as \
     they were then; those runs are kept in `docs/report/runs-2026-12-18`): there A2C's gaits \
     carried over to Box2D (2 of 5) and PPO's did not (0 of 5), and in the A2C screen (seeds 23 \
     and 24, development block; `docs/PHYSICS.md`) training across solvers lifted both seeds' \
     Gymnasium scores to about 300 (303.0 and 296.9, against 292.8 and 99.1 as it is). So tuned \
     A2C across solvers, with the plain preset on the same seeds as the control, on seeds never \
     used and a second test block that nothing, the first block's results included, has looked \
     at.",
];

fn block(w: &mut String, doc: &Report, index: usize, fresh: &[&(Experiment, Vec<crate::cli::batch::SweepRun>)]) {
    let e0 = &fresh[0].0;
    let (n, first) = (doc.eval_episodes, e0.test_first_seed);
    let seeds = (e0.first_seed..e0.first_seed + e0.seeds).map(|s| s.to_string()).collect::<Vec<_>>().join(", ");
    let _ = writeln!(w, "\n### Seeds {seeds}; test block {first}–{}\n", first + n - 1);
    if let Some(note) = BLOCK_NOTES.get(index) {
        let _ = writeln!(w, "{note}\n");
    }
    let _ = writeln!(
        w,
        "| run | seed | taken at: steps, training s, evaluation s | our port: mean ± sd, ≥ 300, fell, mean length | Gymnasium: mean ± sd, ≥ 300, fell, mean length | solved: port / Gymnasium |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|");
    let score = |m: f64, sd: f64, s3: f64, f: f64, len: Option<f64>| {
        let len = len.map_or(String::new(), |l| format!(", {l:.0}"));
        format!("{m:.1} ± {sd:.1}, {:.0}%, {:.0}%{len}", 100.0 * s3, 100.0 * f)
    };
    let yes = |b: bool| if b { "**yes**" } else { "no" };
    let mut summary = Vec::new();
    for &(e, runs) in fresh {
        let (mut port, mut gym, mut both_times) = (Vec::new(), Vec::new(), Vec::new());
        let (mut port_solved, mut gym_solved, mut both) = (0, 0, 0);
        for r in runs {
            let s = &r.summary;
            let Some((b, ev)) = s.best.as_ref().and_then(|b| b.eval.as_ref().map(|ev| (b, ev))) else { continue };
            let (g, gym_ok) = (doc.gym_score(e, r), doc.gym_solved(e, r));
            port.push(ev.mean);
            port_solved += b.solved as usize;
            if let Some(g) = g {
                gym.push(g.mean);
                gym_solved += gym_ok as usize;
            }
            if b.solved && gym_ok {
                both += 1;
                both_times.push((b.at.train_seconds, b.at.eval_seconds, b.at.global_step));
            }
            let _ = writeln!(
                w,
                "| {} | {} | {}, {:.0}, {:.0} | {} | {} | {} / {} |",
                label(e),
                s.seed,
                b.at.global_step,
                b.at.train_seconds,
                b.at.eval_seconds,
                score(ev.mean, ev.std, ev.share_300, ev.share_fell, Some(ev.mean_length)),
                g.map_or("—".into(), |g| score(g.mean, g.std, g.share_300, g.share_fell, g.mean_length)),
                yes(b.solved),
                if g.is_some() { yes(gym_ok) } else { "—" }
            );
        }
        summary.push((label(e), port, gym, port_solved, gym_solved, both, both_times));
    }
    let _ = writeln!(w, "\nOver seeds (mean of the seeds' test means, ± the half-width of a 95% t-interval):\n");
    let _ = writeln!(
        w,
        "| algorithm | seeds | our port | Gymnasium | solved in our port | in Gymnasium | in both | time to the solving policy: training s (median, range), evaluation s, env steps |"
    );
    let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
    for (name, port, gym, ps, gs, both, mut times) in summary {
        let interval = |xs: &[f64]| {
            if xs.is_empty() {
                "—".to_string()
            } else if xs.len() == 1 {
                format!("{:.1} (one seed)", xs[0])
            } else {
                format!("{:.1} ± {:.1}", mean_sd(xs).0, ci95_half_width(xs))
            }
        };
        times.sort_by(|a, b| a.0.total_cmp(&b.0));
        let time = match (times.first(), times.get(times.len() / 2), times.last()) {
            (Some(lo), Some(mid), Some(hi)) => {
                format!("{:.0} ({:.0}–{:.0}), {:.0}, {}", mid.0, lo.0, hi.0, mid.1, mid.2)
            }
            _ => "none solved both".into(),
        };
        let _ = writeln!(
            w,
            "| {} | {} | {} | {} | {ps} of {} | {} | {both} of {} | {time} |",
            name,
            port.len(),
            interval(&port),
            interval(&gym),
            port.len(),
            if gym.is_empty() { "—".to_string() } else { format!("{gs} of {}", gym.len()) },
            port.len()
        );
    }
}

/// A fresh-seed experiment's name in its tables: the algorithm, and how it trained.
pub(super) fn label(e: &Experiment) -> String {
    let how = match &e.randomize {
        None => "",
        Some(r) if r.solvers.is_empty() => ", randomised",
        Some(r) if *r == walker_lab::env::Randomization::across_solvers() => ", across solvers",
        Some(_) => ", randomised and across solvers",
    };
    format!("{}{how}", e.algo.name())
}
