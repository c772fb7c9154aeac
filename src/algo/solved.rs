//! When is BipedalWalker solved, and when did a run first reach 300: the one place for both
//! rules. Gymnasium's rule ("solved") is a mean return of at least 300 over 100 consecutive
//! episodes; the study's rule is an iteration whose best training episode reaches 300.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::metrics::TrainReport;

/// The return that counts as solving BipedalWalker-v3 (the env's own threshold).
pub const SOLVED_RETURN: f64 = crate::env::bipedal_walker::REWARD_THRESHOLD;
/// Over how many episodes the mean is taken.
pub const SOLVED_EPISODES: usize = 100;

/// Periodic evaluations use these seeds (the CLI's and the page's), apart from the final
/// evaluation's (0..n unless a run says otherwise) and from training's (≥ 2^63), so choosing the
/// best policy on them does not bias its reported score.
pub const SELECTION_SEEDS: u64 = 1_000_000;

/// A block of test seeds that nothing looked at while the presets and the physics were tuned
/// (those used 0..100 and the development block 1000..1050): the report's fresh-seed runs are
/// scored here, in both envs.
pub const TEST_SEEDS: u64 = 2_000_000;

/// Gymnasium's rule: at least [`SOLVED_EPISODES`] episodes whose mean return is at least
/// [`SOLVED_RETURN`].
pub fn solved(episodes: usize, mean: f64) -> bool {
    episodes >= SOLVED_EPISODES && mean >= SOLVED_RETURN
}

/// Episodes per block of an evaluation that may stop early ([`evaluate_in_blocks`]): after each
/// block it checks whether the run can still solve.
pub const EVAL_BLOCK: u64 = 10;

/// Whether an evaluation of `total` episodes whose first `done` returns add up to `sum` can no
/// longer solve: not even [`MAX_RETURN`](crate::env::bipedal_walker::MAX_RETURN) (more than any
/// episode returns) on every episode left would lift its mean to [`SOLVED_RETURN`]. An
/// evaluation of fewer than [`SOLVED_EPISODES`] cannot solve at all, and is never cut short.
pub fn cannot_solve(sum: f64, done: usize, total: usize) -> bool {
    let best_rest = (total - done.min(total)) as f64 * crate::env::bipedal_walker::MAX_RETURN;
    total >= SOLVED_EPISODES && sum + best_rest < SOLVED_RETURN * total as f64
}

/// A deterministic evaluation on `seeds` that, with `stop_early`, stops after the first block
/// of [`EVAL_BLOCK`] episodes (in seed order) after which it [`cannot_solve`]: `run` plays the
/// episodes of a block of seeds and returns them in seed order, and `ret` reads an episode's
/// return. Returns the episodes played, in seed order, and whether it stopped early. A solving
/// evaluation is never cut short, so it gives the same episodes as one that runs them all; and
/// where it stops depends only on the returns, not on how `run` shares out its blocks.
pub fn evaluate_in_blocks<T>(
    seeds: std::ops::Range<u64>,
    stop_early: bool,
    ret: impl Fn(&T) -> f64,
    mut run: impl FnMut(std::ops::Range<u64>) -> Result<Vec<T>, String>,
) -> Result<(Vec<T>, bool), String> {
    let total = (seeds.end - seeds.start) as usize;
    if !stop_early || total < SOLVED_EPISODES {
        return Ok((run(seeds)?, false));
    }
    let (mut out, mut sum) = (Vec::with_capacity(total), 0.0);
    let mut at = seeds.start;
    while at < seeds.end {
        let end = (at + EVAL_BLOCK).min(seeds.end);
        for e in run(at..end)? {
            sum += ret(&e);
            out.push(e);
        }
        at = end;
        if at < seeds.end && cannot_solve(sum, out.len(), total) {
            return Ok((out, true));
        }
    }
    Ok((out, false))
}

/// The first iterations at which training reached 300, by both rules, tracked as a run's
/// episodes and iterations arrive (the trainer keeps one; the CLI and the page read it).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Milestones {
    /// The study's rule: the first iteration whose best training episode reached 300.
    pub first_iteration_max_300: Option<u64>,
    /// The first iteration at which the mean of the last 100 training episodes reached 300.
    pub first_iteration_mean100_300: Option<u64>,
    /// The returns of the last [`SOLVED_EPISODES`] training episodes.
    recent: VecDeque<f64>,
}

impl Milestones {
    /// Takes in what a slice of training produced.
    pub fn observe(&mut self, report: &TrainReport) {
        for e in &report.episodes {
            self.recent.push_back(e.episodic_return);
            if self.recent.len() > SOLVED_EPISODES {
                self.recent.pop_front();
            }
            if self.first_iteration_mean100_300.is_none() {
                let mean = self.recent.iter().sum::<f64>() / self.recent.len() as f64;
                if solved(self.recent.len(), mean) {
                    self.first_iteration_mean100_300 = Some(e.iteration);
                }
            }
        }
        if self.first_iteration_max_300.is_none() {
            self.first_iteration_max_300 = report
                .iterations
                .iter()
                .find(|m| m.episodic_return_max.is_some_and(|r| r >= SOLVED_RETURN))
                .map(|m| m.iteration);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::metrics::{EpisodeRecord, IterationMetrics};

    fn episode(iteration: u64, ret: f64) -> EpisodeRecord {
        EpisodeRecord {
            episode: 0,
            global_step: 0,
            iteration,
            episodic_return: ret,
            episodic_length: 1,
            terminated: false,
        }
    }

    #[test]
    fn solved_needs_a_hundred_episodes_at_a_mean_of_300() {
        assert!(solved(100, 300.0));
        assert!(!solved(99, 400.0));
        assert!(!solved(100, 299.9));
    }

    #[test]
    fn an_evaluation_stops_once_the_bound_proves_it_cannot_solve_and_never_when_it_solves() {
        use crate::env::bipedal_walker::MAX_RETURN;
        const { assert!(MAX_RETURN > 370.0 && MAX_RETURN < 385.0) };
        // 100 episodes at 300 solve; at 299.9 they do not, but no block can prove it before the
        // last (the bound leaves too much room), so they all run.
        for (score, stops_after) in [(300.0, None), (299.9, None), (-100.0, Some(20)), (250.0, Some(70))] {
            let mut blocks = Vec::new();
            let (played, stopped) = evaluate_in_blocks(
                1000..1100,
                true,
                |r: &f64| *r,
                |seeds| {
                    blocks.push(seeds.clone());
                    Ok(seeds.map(|_| score).collect())
                },
            )
            .unwrap();
            assert_eq!(stopped, stops_after.is_some(), "{score}");
            assert_eq!(played.len(), stops_after.unwrap_or(100), "{score}");
            assert_eq!(blocks[0], 1000..1010);
            // It stopped at the first block after which the bound rules out 300.
            let k = played.len();
            assert!(k == 100 || cannot_solve(score * k as f64, k, 100), "{score}");
            assert!(!cannot_solve(score * (k - 10) as f64, k - 10, 100), "{score}");
        }
        // Without stop_early, or with fewer than 100 episodes, one call plays them all.
        for (seeds, stop) in [(0..100, false), (0..50, true)] {
            let (played, stopped) = evaluate_in_blocks(
                seeds.clone(),
                stop,
                |r: &f64| *r,
                |s| {
                    assert_eq!(s, seeds);
                    Ok(s.map(|_| -100.0).collect())
                },
            )
            .unwrap();
            assert_eq!((played.len(), stopped), (seeds.count(), false));
        }
        // A failing block fails the evaluation.
        assert!(evaluate_in_blocks(0..100, true, |r: &f64| *r, |_| Err("bad action".into())).is_err());
    }

    #[test]
    fn milestones_record_the_first_crossing_by_each_rule() {
        let mut m = Milestones::default();
        // 99 episodes at 310: not yet 100 of them.
        let r = TrainReport {
            episodes: (0..99).map(|_| episode(0, 310.0)).collect(),
            iterations: vec![IterationMetrics { iteration: 0, episodic_return_max: Some(299.0), ..Default::default() }],
            env_steps: 0,
        };
        m.observe(&r);
        assert_eq!((m.first_iteration_max_300, m.first_iteration_mean100_300), (None, None));
        let r = TrainReport {
            episodes: vec![episode(1, 290.0), episode(2, 320.0)],
            iterations: vec![
                IterationMetrics { iteration: 1, episodic_return_max: Some(300.0), ..Default::default() },
                IterationMetrics { iteration: 2, episodic_return_max: Some(320.0), ..Default::default() },
            ],
            env_steps: 0,
        };
        m.observe(&r);
        // After episode 100 the mean is (99·310 + 290)/100 = 309.8 (iteration 1).
        assert_eq!(m.first_iteration_max_300, Some(1));
        assert_eq!(m.first_iteration_mean100_300, Some(1));
    }
}
