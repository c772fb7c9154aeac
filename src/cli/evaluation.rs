//! A run's evaluations: the periodic ones on the selection seeds (and, with `--solved-in both`,
//! the checks in Gymnasium's env that follow those that solve), the rule `--until-solved` stops
//! by, and the held-out evaluations at the end (`finish`).

use std::time::Instant;

use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{self, evaluate_in_blocks, Policy, Trainer};
use walker_lab::env::episodes::{limit_shares, EpisodeReport, Summary};

use super::gymnasium::{self, GymCheck};
use super::parallel::evaluate_parallel;
use super::run::{solved, RunOptions, RunOutput, RunSummary, SELECTION_SEEDS};

/// One periodic evaluation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvalPoint {
    pub iteration: u64,
    pub global_step: u64,
    pub train_seconds: f64,
    /// Periodic evaluation seconds so far: this evaluation, every one before it, and the checks
    /// in Gymnasium's env that followed those before (its own check comes after it, and is in
    /// the next point's figure and in `RunSummary::eval_seconds`).
    #[serde(default)]
    pub eval_seconds: f64,
    /// Over the episodes played: all of them unless `stopped_after`.
    pub mean: f64,
    pub std: f64,
    pub share_300: f64,
    /// With `--until-solved`, an evaluation stops once it gives up (`--eval-stop`,
    /// `algo::evaluate_in_blocks`): then the episodes it played, whose mean this is (absent when
    /// it played them all).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped_after: Option<u64>,
    /// The share of the episodes' steps each joint (hip 0, knee 0, hip 1, knee 1) was at its
    /// lower and upper limit (`env::episodes::limit_shares`); absent in runs written before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_limit: Option<[[f64; 2]; 4]>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BestPolicy {
    /// When it was taken, and its score on the selection seeds.
    pub at: EvalPoint,
    /// Its deterministic evaluation on the held-out seeds.
    pub eval: Option<Summary>,
    pub solved: bool,
}

impl RunSummary {
    /// Whether the run has met `--until-solved`'s rule: a periodic evaluation solved on the
    /// selection seeds, and with `both` the check in Gymnasium's env that followed one.
    /// With a `margin` above 0, only an evaluation (and check) that solved with the margin to
    /// spare counts; with a streak above 1, that many of them in a row.
    pub fn solved_for_stop(&self, opts: &RunOptions) -> bool {
        self.stop_met(opts.gymnasium_check.is_some(), opts.stop_margin, opts.stop_streak)
    }

    fn stop_met(&self, both: bool, margin: f64, streak: u64) -> bool {
        if streak > 1 {
            return self.streak_met_wall_seconds.is_some();
        }
        match (margin > 0.0, both) {
            (true, _) => self.margin_met_wall_seconds.is_some(),
            (false, false) => self.first_iteration_eval_300.is_some(),
            (false, true) => self.gymnasium_checks.last().is_some_and(|c| c.solved),
        }
    }

    /// After a periodic evaluation: whether it (and its check) met the stop's rule for one
    /// evaluation, at what wall-clock (`met`), which starts or extends the streak of those in
    /// a row or ends it; a `margin` above 0 records its first, a `streak` above 1 the one that
    /// completed it.
    pub(super) fn record_stop_rule(&mut self, met: Option<f64>, margin: f64, streak: u64) {
        if margin > 0.0 && self.margin_met_wall_seconds.is_none() {
            self.margin_met_wall_seconds = met;
        }
        self.stop_streak = if met.is_some() { self.stop_streak + 1 } else { 0 };
        if streak > 1 && self.stop_streak >= streak && self.streak_met_wall_seconds.is_none() {
            self.streak_met_wall_seconds = met;
        }
    }

    /// Wall-clock seconds from the start to the policy that met `--until-solved`'s rule.
    pub fn solved_wall_seconds(&self) -> Option<f64> {
        if self.streak_met_wall_seconds.is_some() {
            return self.streak_met_wall_seconds;
        }
        if self.margin_met_wall_seconds.is_some() {
            return self.margin_met_wall_seconds;
        }
        match self.gymnasium_checks.last() {
            Some(c) => c.solved.then_some(c.wall_seconds),
            None => self.first_eval_300_wall_seconds,
        }
    }
}

/// Scores the policy on the selection seeds: the first solving evaluation, and the best policy
/// so far (kept as a policy file). Evaluations run on the nominal env (`EnvConfig::nominal`:
/// no domain randomisation), whatever the training env.
pub(super) fn periodic_evaluation(
    opts: &RunOptions,
    trainer: &Trainer,
    train_seconds: f64,
    clock: &dyn Fn() -> f64,
    bar: &ProgressBar,
    summary: &mut RunSummary,
    best: &mut Option<PolicyFile>,
) -> Result<(), String> {
    let t = Instant::now();
    let seeds = SELECTION_SEEDS..SELECTION_SEEDS + opts.eval_episodes.max(1);
    let (policy, env) = (trainer.policy(), opts.env.nominal());
    // Racing to a solving policy, an evaluation that gives up (`--eval-stop`) stops there.
    let (episodes, stopped) = evaluate_in_blocks(
        seeds,
        opts.until_solved.then_some(opts.eval_stop),
        |e: &EpisodeReport| e.ret,
        |block| evaluate_parallel(&policy, &env, block, opts.threads),
    )?;
    let s = Summary::of(&episodes);
    let limits = limit_shares(&episodes);
    summary.eval_seconds += t.elapsed().as_secs_f64();
    let point = EvalPoint {
        iteration: trainer.iteration() - 1,
        global_step: trainer.global_step(),
        train_seconds,
        eval_seconds: summary.eval_seconds,
        mean: s.mean,
        std: s.std,
        share_300: s.share_300,
        stopped_after: stopped.map(|_| episodes.len() as u64),
        at_limit: Some(limits),
    };
    if opts.progress {
        bar.suspend(|| {
            eprintln!(
                "evaluation at iteration {} ({} steps): {:.1} ± {:.1}, ≥ 300 {:.0}%, hips at their upper limit {:.0}% / {:.0}%{}",
                point.iteration,
                point.global_step,
                s.mean,
                s.std,
                100.0 * s.share_300,
                100.0 * limits[0][1],
                100.0 * limits[2][1],
                stopped.map_or(String::new(), |by| {
                    format!(" (stopped after {} episodes: {})", episodes.len(), by.reason())
                })
            )
        });
    }
    if solved(&s) && summary.first_iteration_eval_300.is_none() {
        summary.first_iteration_eval_300 = Some(point.iteration);
        summary.first_eval_300_steps = Some(point.global_step);
        summary.first_eval_300_seconds = Some(train_seconds);
    }
    // With --solved-in both, a policy that solves here (with --stop-margin's points to spare)
    // is played in Gymnasium's env too, on its selection seeds; one that solves there is the
    // run's policy whatever its mean here.
    let spares = |mean: f64| mean >= algo::solved::SOLVED_RETURN + opts.stop_margin;
    let mut solved_both = false;
    // Whether this evaluation (and its check) met the stop's rule for one evaluation, and when.
    let mut met = None;
    if let (true, Some(dir)) = (solved(&s) && spares(s.mean), &opts.gymnasium_check) {
        let check = gymnasium_check(opts, trainer, dir, &point, clock, bar)?;
        summary.eval_seconds += check.seconds;
        solved_both = check.solved;
        if check.solved && spares(check.mean) {
            met = Some(check.wall_seconds);
        }
        summary.gymnasium_checks.push(check);
    } else if opts.gymnasium_check.is_none() && solved(&s) && spares(s.mean) {
        met = Some(clock());
    }
    if opts.until_solved {
        summary.record_stop_rule(met, opts.stop_margin, opts.stop_streak);
    }
    // The evaluation that completes a streak is the one the run stops at, and its policy the run's.
    let completes_streak = opts.stop_streak > 1 && summary.stop_streak >= opts.stop_streak;
    // The best policy so far: one evaluated on every episode beats one whose evaluation stopped
    // early (a mean over the episodes that showed it could not solve), then the higher mean.
    let rank = |p: &EvalPoint| (p.stopped_after.is_none(), p.mean);
    if solved_both || completes_streak || summary.best.as_ref().is_none_or(|b| rank(&point) > rank(&b.at)) {
        *best = Some(PolicyFile::from_trainer(trainer, None, &opts.env, opts.seed)?);
        summary.best = Some(BestPolicy { at: point.clone(), eval: None, solved: false });
    }
    summary.evaluations.push(point);
    Ok(())
}

/// The check `--solved-in both` makes after an evaluation (`point`) that solved on our port: the
/// policy written into the run's directory `dir` and played in Gymnasium's env on its selection
/// seeds (`gymnasium::check`).
fn gymnasium_check(
    opts: &RunOptions,
    trainer: &Trainer,
    dir: &std::path::Path,
    point: &EvalPoint,
    clock: &dyn Fn() -> f64,
    bar: &ProgressBar,
) -> Result<GymCheck, String> {
    let t = Instant::now();
    let name = format!("gymnasium-check-{}.json", point.iteration);
    let path = dir.join(&name);
    let file = PolicyFile::from_trainer(trainer, Some(opts.preset), &opts.env, opts.seed)?;
    std::fs::write(&path, file.to_json()).map_err(|e| format!("{}: {e}", path.display()))?;
    let (episodes, mean, share_fell) =
        gymnasium::check(&path, SELECTION_SEEDS, opts.eval_episodes, opts.env.hardcore, opts.threads, opts.eval_stop)?;
    let seconds = t.elapsed().as_secs_f64();
    let solved = algo::solved(episodes as usize, mean);
    if opts.progress {
        bar.suspend(|| {
            eprintln!(
                "  in Gymnasium's env: {mean:.1} over {episodes} episodes, fell {:.0}% ({seconds:.1} s){}",
                100.0 * share_fell,
                if solved { ": solved in both" } else { "" }
            )
        });
    }
    Ok(GymCheck {
        policy: name,
        iteration: point.iteration,
        global_step: point.global_step,
        episodes,
        mean,
        share_fell,
        solved,
        seconds,
        wall_seconds: clock(),
    })
}

/// The end of every run: the final and best policy files go to `save` (if any) first, so an
/// evaluation failure cannot lose the trained weights; then both policies are evaluated on the
/// held-out seeds (`test_first_seed`..).
pub fn finish(
    opts: &RunOptions,
    out: &mut RunOutput,
    mut save: Option<impl FnMut(&str, &PolicyFile) -> Result<(), String>>,
) -> Result<(), String> {
    out.summary.preset = opts.preset.name().to_string();
    out.summary.test_first_seed = opts.test_first_seed;
    // A diverged run's final networks are not finite: only its best policy is kept.
    let diverged = out.summary.diverged.is_some();
    if let Some(save) = save.as_mut().filter(|_| !diverged) {
        let file = PolicyFile::from_trainer(&out.trainer, Some(opts.preset), &opts.env, opts.seed)?;
        save("policy.json", &file)?;
    }
    if let Some(best) = out.best.as_mut() {
        best.preset = Some(opts.preset);
        if let Some(save) = save.as_mut() {
            save("best-policy.json", best)?;
        }
        if let Some(b) = out.summary.best.as_mut().filter(|_| opts.eval_episodes > 0) {
            let t = Instant::now();
            let s = held_out(&best.policy()?, opts)?;
            out.summary.test_eval_seconds += t.elapsed().as_secs_f64();
            b.solved = solved(&s);
            b.eval = Some(s);
        }
    }
    if opts.eval_episodes > 0 && !diverged {
        let t = Instant::now();
        let s = held_out(&out.trainer.policy(), opts)?;
        out.summary.test_eval_seconds += t.elapsed().as_secs_f64();
        out.summary.solved = solved(&s);
        out.summary.eval = Some(s);
    }
    Ok(())
}

fn held_out(policy: &Policy, opts: &RunOptions) -> Result<Summary, String> {
    let first = opts.test_first_seed;
    let end = first.checked_add(opts.eval_episodes).ok_or("the test seeds overflow u64")?;
    Ok(Summary::of(&evaluate_parallel(policy, &opts.env.nominal(), first..end, opts.threads)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run's stop after evaluations that met (`Some(wall-clock)`) or missed the rule for one.
    fn after(met: &[Option<f64>], margin: f64, streak: u64) -> RunSummary {
        let mut s = RunSummary::default();
        for &m in met {
            s.record_stop_rule(m, margin, streak);
        }
        s
    }

    #[test]
    fn a_streak_of_two_stops_only_after_two_evaluations_in_a_row_and_at_the_second() {
        let s = after(&[Some(10.0), None, Some(30.0)], 0.0, 2);
        assert_eq!((s.stop_streak, s.stop_met(false, 0.0, 2)), (1, false), "a miss between them starts it again");
        let s = after(&[Some(10.0), None, Some(30.0), Some(40.0)], 0.0, 2);
        assert!(s.stop_met(false, 0.0, 2));
        assert_eq!(s.solved_wall_seconds(), Some(40.0), "the stop's wall-clock is the one that completed the streak");
        // Three in a row need three.
        let s = after(&[Some(10.0), Some(20.0), None, Some(30.0), Some(40.0)], 0.0, 3);
        assert!(!s.stop_met(false, 0.0, 3));
        assert!(after(&[Some(10.0), Some(20.0), Some(30.0)], 0.0, 3).stop_met(false, 0.0, 3));
    }

    #[test]
    fn a_margin_with_a_streak_counts_only_evaluations_that_met_it_and_records_the_first() {
        // `met` is already the margin's verdict; the margin's own field keeps its first.
        let s = after(&[Some(10.0), Some(20.0)], 2.0, 2);
        assert_eq!((s.margin_met_wall_seconds, s.streak_met_wall_seconds), (Some(10.0), Some(20.0)));
        assert!(s.stop_met(false, 2.0, 2));
        assert_eq!(s.solved_wall_seconds(), Some(20.0), "the streak decides when the run stopped");
        let s = after(&[Some(10.0)], 2.0, 2);
        assert!(!s.stop_met(false, 2.0, 2), "one evaluation with the margin is not yet a streak of two");
    }

    #[test]
    fn a_streak_of_one_is_the_rule_as_before() {
        let s = after(&[None, Some(20.0)], 0.0, 1);
        assert_eq!((s.stop_streak, s.streak_met_wall_seconds), (1, None), "no streak field without a streak");
        // Without a check the first solving evaluation decides, as before (its own fields).
        let mut s = RunSummary { first_iteration_eval_300: Some(7), ..RunSummary::default() };
        assert!(s.stop_met(false, 0.0, 1));
        assert!(!s.stop_met(true, 0.0, 1), "with --solved-in both a check must have solved");
        s.record_stop_rule(None, 0.0, 1);
        assert_eq!(s.stop_streak, 0);
    }
}
