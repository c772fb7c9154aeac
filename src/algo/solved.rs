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

/// When an evaluation racing to a solving policy (`--until-solved`) gives up, at the end of a
/// block of [`EVAL_BLOCK`] episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EvalStop {
    /// Once it [`cannot_solve`]: a solving evaluation is never cut short.
    #[default]
    Bound,
    /// Also once it is [`unlikely_to_solve`]: an evaluation whose episodes so far make a
    /// solving mean a less than one-in-a-thousand chance. It may cut short an evaluation that
    /// would have solved (it never passes one that does not), so it changes which policy a race
    /// stops at, never what "solved" means.
    Likely,
}

impl EvalStop {
    pub const ALL: [EvalStop; 2] = [Self::Bound, Self::Likely];

    /// The rule [`EvalStop::name`] names; an error naming `text` and the rules otherwise.
    pub fn parse(text: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|r| r.name() == text).ok_or_else(|| {
            let names: Vec<&str> = Self::ALL.iter().map(|r| r.name()).collect();
            format!("eval stop must be one of {}, got {text:?}", names.join(", "))
        })
    }

    /// Whether an evaluation of `total` episodes whose first episodes are `so_far` gives up, and
    /// by which rule: `Bound` once it [`cannot_solve`] (under either rule), `Likely` once, short
    /// of that, it is [`unlikely_to_solve`] under `Likely`.
    pub fn gives_up(self, so_far: &Tally, total: usize) -> Option<EvalStop> {
        if cannot_solve(so_far.sum, so_far.n, total) {
            Some(Self::Bound)
        } else {
            (self == Self::Likely && unlikely_to_solve(so_far, total)).then_some(Self::Likely)
        }
    }

    /// The rule's name, as [`EvalStop::parse`] reads it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bound => "bound",
            Self::Likely => "likely",
        }
    }

    /// What a stop by this rule says: why the evaluation gave up.
    pub fn reason(self) -> &'static str {
        match self {
            Self::Bound => "it cannot solve",
            Self::Likely => "a solving mean is unlikely",
        }
    }
}

/// The count, sum and sum of squares of the returns an evaluation has played so far.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    pub n: usize,
    pub sum: f64,
    pub sum_sq: f64,
}

impl Tally {
    pub fn add(&mut self, ret: f64) {
        self.n += 1;
        self.sum += ret;
        self.sum_sq += ret * ret;
    }
}

/// The one-sided normal quantile of [`unlikely_to_solve`]'s one-in-a-thousand (Φ(−3.09) ≈ 0.001).
pub const UNLIKELY_Z: f64 = 3.09;

/// Whether an evaluation of `total` episodes whose first episodes are `so_far` has less than a
/// one-in-a-thousand chance of a solving mean, by a normal prediction of the episodes left: their
/// sum is drawn around `rest · m` (m the mean so far) with variance `rest · s² · (1 + rest / n)`
/// (s² the variance so far: the spread of one episode and the doubt about m), s at least one
/// point. The episodes are one policy's on independent seeds. A gait's returns have a long tail
/// down (falls) and a short one up (about 330 at best), so the normal prediction overrates the
/// chance of catching up, and the rule errs towards playing on. Needs at least [`EVAL_BLOCK`]
/// episodes played and [`SOLVED_EPISODES`] in all.
pub fn unlikely_to_solve(so_far: &Tally, total: usize) -> bool {
    let (n, rest) = (so_far.n as f64, total.saturating_sub(so_far.n) as f64);
    if total < SOLVED_EPISODES || (so_far.n as u64) < EVAL_BLOCK || rest == 0.0 {
        return false;
    }
    let mean = so_far.sum / n;
    let var = ((so_far.sum_sq - n * mean * mean) / (n - 1.0)).max(1.0);
    let shortfall = SOLVED_RETURN * total as f64 - so_far.sum - rest * mean;
    shortfall > UNLIKELY_Z * (rest * var * (1.0 + rest / n)).sqrt()
}

/// A deterministic evaluation on `seeds` that, with `stop` (racing to a solving policy), stops
/// after the first block of [`EVAL_BLOCK`] episodes (in seed order) after which it
/// [gives up](EvalStop::gives_up): `run` plays the episodes of a block of seeds and returns them
/// in seed order, and `ret` reads an episode's return. Returns the episodes played, in seed order,
/// and, if it stopped early, the rule that stopped it ([`EvalStop::gives_up`]). Under
/// [`EvalStop::Bound`] a solving evaluation is never cut short, so it gives the same episodes as
/// one that runs them all; under either rule where it stops depends only on the returns, not on
/// how `run` shares out its blocks.
pub fn evaluate_in_blocks<T>(
    seeds: std::ops::Range<u64>,
    stop: Option<EvalStop>,
    ret: impl Fn(&T) -> f64,
    mut run: impl FnMut(std::ops::Range<u64>) -> Result<Vec<T>, String>,
) -> Result<(Vec<T>, Option<EvalStop>), String> {
    let total = (seeds.end - seeds.start) as usize;
    let Some(rule) = stop.filter(|_| total >= SOLVED_EPISODES) else {
        return Ok((run(seeds)?, None));
    };
    let (mut out, mut tally) = (Vec::with_capacity(total), Tally::default());
    let mut at = seeds.start;
    while at < seeds.end {
        let end = (at + EVAL_BLOCK).min(seeds.end);
        for e in run(at..end)? {
            tally.add(ret(&e));
            out.push(e);
        }
        at = end;
        if at < seeds.end {
            if let Some(by) = rule.gives_up(&tally, total) {
                return Ok((out, Some(by)));
            }
        }
    }
    Ok((out, None))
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
                Some(EvalStop::Bound),
                |r: &f64| *r,
                |seeds| {
                    blocks.push(seeds.clone());
                    Ok(seeds.map(|_| score).collect())
                },
            )
            .unwrap();
            assert_eq!(stopped, stops_after.map(|_| EvalStop::Bound), "{score}");
            assert_eq!(played.len(), stops_after.unwrap_or(100), "{score}");
            assert_eq!(blocks[0], 1000..1010);
            // It stopped at the first block after which the bound rules out 300.
            let k = played.len();
            assert!(k == 100 || cannot_solve(score * k as f64, k, 100), "{score}");
            assert!(!cannot_solve(score * (k - 10) as f64, k - 10, 100), "{score}");
        }
        // Without a stop rule, or with fewer than 100 episodes, one call plays them all.
        for (seeds, stop) in [(0..100, None), (0..50, Some(EvalStop::Bound)), (0..50, Some(EvalStop::Likely))] {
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
            assert_eq!((played.len(), stopped), (seeds.count(), None));
        }
        // A failing block fails the evaluation.
        assert!(evaluate_in_blocks(0..100, Some(EvalStop::Bound), |r: &f64| *r, |_| Err("bad action".into())).is_err());
    }

    /// Plays `returns` through `evaluate_in_blocks` under `rule`: the episodes played.
    fn played(rule: EvalStop, returns: &[f64]) -> usize {
        stop(rule, returns).0
    }

    /// As [`played`], with the rule that stopped it, if one did.
    fn stop(rule: EvalStop, returns: &[f64]) -> (usize, Option<EvalStop>) {
        let (out, by) = evaluate_in_blocks(
            0..returns.len() as u64,
            Some(rule),
            |r: &f64| *r,
            |s| Ok(s.map(|i| returns[i as usize]).collect()),
        )
        .unwrap();
        (out.len(), by)
    }

    #[test]
    fn the_likely_rule_gives_up_on_a_gait_clearly_short_of_300_and_plays_on_when_it_may_still_solve() {
        // 280 and 300 in turn (mean 290): the bound waits until the 90th episode, the likely rule
        // stops after the first block.
        let short: Vec<f64> = (0..100).map(|i| if i % 2 == 0 { 280.0 } else { 300.0 }).collect();
        assert_eq!((played(EvalStop::Bound, &short), played(EvalStop::Likely, &short)), (90, 10));
        // Each stop names the rule that made it: the bound's under either rule once 300 is out
        // of reach (falls from the start: out of reach after 20), the likely rule's before that.
        assert_eq!(stop(EvalStop::Bound, &short), (90, Some(EvalStop::Bound)));
        assert_eq!(stop(EvalStop::Likely, &short), (10, Some(EvalStop::Likely)));
        assert_eq!(stop(EvalStop::Bound, &[-100.0; 100]), (20, Some(EvalStop::Bound)));
        assert_eq!(stop(EvalStop::Likely, &[-100.0; 100]), (10, Some(EvalStop::Likely)));
        assert_eq!(stop(EvalStop::Likely, &[400.0; 100]), (100, None));
        // 299.9 on every episode misses by a tenth: too close to call before the end.
        assert_eq!(played(EvalStop::Likely, &[299.9; 100]), 100);
        // Two falls in the first ten of a gait at 312 (mean 229.6 after them): it still plays on,
        // and solves.
        let mut falls = vec![312.0; 100];
        falls[3] = -100.0;
        falls[7] = -100.0;
        assert_eq!(played(EvalStop::Likely, &falls), 100);
        assert!(solved(100, falls.iter().sum::<f64>() / 100.0));
        // Fewer than ten played, or fewer than 100 in all: never.
        let t = |n: usize, ret: f64| {
            let mut t = Tally::default();
            (0..n).for_each(|_| t.add(ret));
            t
        };
        assert!(!unlikely_to_solve(&t(9, 0.0), 100));
        assert!(!unlikely_to_solve(&t(10, 0.0), 99));
        assert!(unlikely_to_solve(&t(10, 0.0), 100));
    }

    #[test]
    fn the_likely_rule_rarely_cuts_short_an_evaluation_that_would_have_solved() {
        // Gaits that fall on 1.5% of episodes (about -100) and otherwise score 310 ± 8: a mean of
        // about 304. Of the 2,000 evaluations of 100 such episodes that solve, the likely rule
        // may cut short under 1% (it aims at 0.1%); of gaits at 285 ± 8 that never fall, it gives
        // up on nearly all within 30 episodes, where the bound plays about 80.
        let mut rng = crate::random::Rng::new(7);
        let mut gait = |fall: f64, mean: f64| -> Vec<f64> {
            (0..100)
                .map(|_| if rng.uniform01() < fall { -100.0 + 20.0 * rng.normal() } else { mean + 8.0 * rng.normal() })
                .collect()
        };
        let (mut solving, mut cut_short) = (0, 0);
        while solving < 2000 {
            let r = gait(0.015, 310.0);
            if solved(100, r.iter().sum::<f64>() / 100.0) {
                solving += 1;
                cut_short += usize::from(played(EvalStop::Likely, &r) < 100);
            }
        }
        println!("solving evaluations cut short: {cut_short} of 2000");
        assert!(cut_short < 20, "{cut_short} of 2000 solving evaluations cut short");
        let (mut quick, mut bound) = (0, 0);
        for _ in 0..200 {
            let r = gait(0.0, 285.0);
            quick += usize::from(played(EvalStop::Likely, &r) <= 30);
            bound += played(EvalStop::Bound, &r);
        }
        println!("gaits at 285: {quick} of 200 stopped within 30 episodes; the bound played {bound} episodes in all");
        assert!(quick >= 190, "{quick} of 200 stopped within 30 episodes");
        assert!(bound >= 200 * 70, "the bound played {bound} episodes in all");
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
