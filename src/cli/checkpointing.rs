//! A run's checkpoints as the CLI keeps them (issue 14): the core's checkpoint file
//! (`algo::checkpoint`) with the run's own progress in its `run` part — the summary so far, the
//! best policy, the episodes (the curve is rebuilt from them), and how long each output file
//! was — written atomically (a temporary file, then a rename), so a kill at any moment leaves
//! the last whole checkpoint.
//! The run's output files, which a checkpoint marks and a resume cuts back to the mark, are
//! `run_files.rs`; Ctrl-C, which makes a run checkpoint and stop, is `interrupts.rs`.

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use walker_lab::algo::checkpoint::Checkpoint;
use walker_lab::algo::metrics::episode_stats;
use walker_lab::algo::{EpisodeRecord, EvalStop};

use super::run::{Budget, RunOptions, RunSummary};
use super::run_files::FileMark;

/// The file name of a run's checkpoint in its directory.
pub const FILE: &str = "checkpoint.json";

/// What marks a checkpoint's `run` part as the CLI's.
const KIND: &str = "walker-lab-cli-run";

/// When a run writes its checkpoint.
#[derive(Clone, Debug)]
pub struct Checkpointing {
    pub path: PathBuf,
    /// Every this many iterations (0: not by iterations).
    pub every_iterations: u64,
    /// Every this many seconds of the run (0: not by time).
    pub every_seconds: f64,
}

impl Checkpointing {
    /// Whether a checkpoint is due, `iterations` and `seconds` after the last one.
    pub fn due(&self, iterations: u64, seconds: f64) -> bool {
        (self.every_iterations > 0 && iterations >= self.every_iterations)
            || (self.every_seconds > 0.0 && seconds >= self.every_seconds)
    }
}

/// `--checkpoint-seconds`: 0 (off) or a positive number of seconds.
pub fn check_seconds(seconds: f64) -> Result<(), String> {
    if seconds.is_nan() || seconds < 0.0 {
        return Err(format!("--checkpoint-seconds {seconds}: give 0 (not by time) or a number of seconds"));
    }
    Ok(())
}

/// The run's settings that are not in the core's checkpoint: a checkpoint resumes only the run
/// it was taken from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StoredOptions {
    pub preset: String,
    pub budget: Budget,
    pub eval_every: u64,
    pub eval_episodes: u64,
    pub test_first_seed: u64,
    #[serde(default)]
    pub until_solved: bool,
    /// `--solved-in both`: solved in Gymnasium's env too.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub solved_in_both: bool,
    /// `--stop-margin` (0, and absent, without one).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stop_margin: f64,
    /// `--eval-stop` (`bound`, and absent, without one).
    #[serde(default, skip_serializing_if = "is_bound")]
    pub eval_stop: EvalStop,
    /// `--stop-streak` (1, and absent, without one).
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub stop_streak: u64,
}

fn one() -> u64 {
    1
}

fn is_one(n: &u64) -> bool {
    *n == 1
}

fn is_bound(rule: &EvalStop) -> bool {
    *rule == EvalStop::Bound
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl RunOptions {
    /// The settings a checkpoint keeps besides the core's (config, env, seed).
    pub fn stored(&self) -> StoredOptions {
        StoredOptions {
            preset: self.preset.name().to_string(),
            budget: self.budget,
            eval_every: self.eval_every,
            eval_episodes: self.eval_episodes,
            test_first_seed: self.test_first_seed,
            until_solved: self.until_solved,
            solved_in_both: self.gymnasium_check.is_some(),
            stop_margin: self.stop_margin,
            eval_stop: self.eval_stop,
            stop_streak: self.stop_streak,
        }
    }

    /// Whether a checkpoint was taken from a run with these options; why not if not.
    pub fn matches(&self, core: &Checkpoint, progress: &Progress) -> Result<(), String> {
        // Configs compare as JSON text, as a batch's stored results do.
        let (stored, given) = (core.config.to_string(), self.config.to_json().to_string());
        let what = if stored != given {
            "config"
        } else if core.env != self.env {
            "env"
        } else if core.seed != self.seed {
            "seed"
        } else if progress.options != self.stored() {
            "budget, evaluation or preset"
        } else {
            return Ok(());
        };
        Err(format!("the checkpoint is of a run with another {what}"))
    }
}

/// One iteration's point of the reward curve: (iteration, best episode, mean episode).
pub type CurvePoint = (u64, Option<f64>, Option<f64>);

/// The CLI's part of a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    pub kind: String,
    pub options: StoredOptions,
    /// The summary so far: the periodic evaluations, the first to solve, the best one's point.
    pub summary: RunSummary,
    /// Training seconds so far (collection and updates).
    pub train_seconds: f64,
    /// The run clock's seconds so far (evaluations included), so wall times continue.
    pub clock_seconds: f64,
    /// The best periodic evaluation's policy file, as its JSON text.
    pub best: Option<String>,
    /// The curve is the episodes' per-iteration best and mean, so a checkpoint does not store
    /// it (it was a third of one) and [`load`] rebuilds it from them; one written before reads
    /// its own, which is the same.
    #[serde(default, skip_serializing)]
    pub curve: Vec<CurvePoint>,
    pub episodes: Vec<EpisodeRecord>,
    pub files: Vec<FileMark>,
}

/// Writes `text` to `path` so that the file is either the old one or the new one whole: a
/// temporary file beside it, synced, then renamed over it.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("json.tmp");
    let io = |e: std::io::Error| format!("{}: {e}", tmp.display());
    let mut f = File::create(&tmp).map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)?;
    f.sync_all().map_err(io)?;
    drop(f);
    fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))?;
    // The rename itself reaches the disk with the directory.
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        File::open(dir).and_then(|d| d.sync_all()).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    Ok(())
}

/// Writes a checkpoint: the core's state with the run's progress.
pub fn save(path: &Path, core: Checkpoint, progress: &Progress) -> Result<(), String> {
    let run = serde_json::to_value(progress).expect("progress serialises");
    write_atomic(path, &core.with_run(run).to_json())
}

/// Reads a run's checkpoint and its CLI part; a file that is not one is refused saying why.
pub fn load(path: &Path) -> Result<(Checkpoint, Progress), String> {
    let text = fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let core = Checkpoint::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let run = core.run.clone().ok_or_else(|| {
        format!(
            "{}: a checkpoint without the CLI's progress (saved by the page?), which `--resume` needs",
            path.display()
        )
    })?;
    let progress: Progress =
        serde_json::from_value(run).map_err(|e| format!("{}: the run's progress: {e}", path.display()))?;
    if progress.kind != KIND {
        return Err(format!("{}: its progress is of kind {:?}, not {KIND:?}", path.display(), progress.kind));
    }
    let mut progress = progress;
    if progress.curve.is_empty() {
        progress.curve = curve_of(&progress.episodes, core.iteration);
    }
    Ok((core, progress))
}

/// The reward curve of `iterations` iterations whose episodes are `episodes` (in order): each
/// iteration's best and mean episode, by the same sums as its metrics (`episode_stats`), and
/// none for an iteration in which no episode ended.
pub fn curve_of(episodes: &[EpisodeRecord], iterations: u64) -> Vec<CurvePoint> {
    let mut rest = episodes;
    (0..iterations)
        .map(|i| {
            let n = rest.iter().take_while(|e| e.iteration == i).count();
            let (mean, max, _) = episode_stats(&rest[..n]);
            rest = &rest[n..];
            (i, max, mean)
        })
        .collect()
}

impl Progress {
    pub fn new(options: StoredOptions) -> Self {
        Self {
            kind: KIND.into(),
            options,
            summary: RunSummary::default(),
            train_seconds: 0.0,
            clock_seconds: 0.0,
            best: None,
            curve: Vec::new(),
            episodes: Vec::new(),
            files: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn episode(iteration: u64, episodic_return: f64) -> EpisodeRecord {
        EpisodeRecord { episode: 0, global_step: 0, iteration, episodic_return, episodic_length: 10, terminated: true }
    }

    #[test]
    fn the_curve_is_rebuilt_from_the_episodes_iteration_by_iteration() {
        // Iterations 0 and 3 had no episode end; 1 had two, 2 one.
        let eps = [episode(1, -100.0), episode(1, 50.0), episode(2, 7.5)];
        assert_eq!(
            curve_of(&eps, 5),
            vec![
                (0, None, None),
                (1, Some(50.0), Some(-25.0)),
                (2, Some(7.5), Some(7.5)),
                (3, None, None),
                (4, None, None)
            ]
        );
        assert!(curve_of(&[], 0).is_empty());
    }

    #[test]
    fn a_checkpoint_stores_no_curve_and_one_written_with_a_curve_still_reads() {
        let mut p = Progress::new(StoredOptions {
            preset: "tuned".into(),
            budget: Budget::Steps(100),
            eval_every: 0,
            eval_episodes: 100,
            test_first_seed: 0,
            until_solved: false,
            solved_in_both: false,
            stop_margin: 0.0,
            eval_stop: EvalStop::Bound,
            stop_streak: 1,
        });
        p.curve = vec![(0, Some(1.0), Some(1.0))];
        let mut json = serde_json::to_value(&p).unwrap();
        assert!(json.get("curve").is_none(), "{json}");
        json["curve"] = serde_json::json!([[0, 1.0, 1.0]]);
        let back: Progress = serde_json::from_value(json).unwrap();
        assert_eq!(back.curve, p.curve);
    }
}
