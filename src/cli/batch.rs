//! A batch of runs over one parameter's values × seeds, shared by `sweep` and `report`: the jobs,
//! running them resumably in parallel (a finished run is not run again, a half-finished one
//! continues from its checkpoint); its outputs are `batch_outputs.rs`.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::json;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::{AlgoConfig, EvalStop, Preset};
use walker_lab::env::EnvConfig;

use super::checkpointing::{self, Checkpointing};
use super::parallel::run_queue;
use super::plan::PlannedRun;
use super::run::{finish, Budget, RunOptions, RunSummary};
use super::run_files::RunFiles;

/// One finished run of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SweepRun {
    pub value: f64,
    pub summary: RunSummary,
    /// Per iteration: (iteration, best episode, mean episode) — the curves.
    pub curve: Vec<(u64, Option<f64>, Option<f64>)>,
}

/// One run to do: the swept value, the seed, the full config, where its files go and the name
/// messages give it (its directory below the batch's root).
pub struct Job {
    pub value: f64,
    pub seed: u64,
    pub config: AlgoConfig,
    pub dir: PathBuf,
    pub name: String,
}

/// What every run of a batch shares.
pub struct Batch<'a> {
    pub env: EnvConfig,
    pub preset: Preset,
    pub budget: Budget,
    pub eval_every: u64,
    pub eval_episodes: u64,
    /// The held-out evaluation's first seed (`RunOptions::test_first_seed`).
    pub test_first_seed: u64,
    /// Names the swept parameter in progress lines ("lambda", "alpha").
    pub param: &'a str,
    pub json: bool,
    /// Also write metrics.jsonl and the policy files (the report keeps only what it commits).
    pub metrics: bool,
    pub policies: bool,
    /// Each run's checkpoint: every this many iterations (0: not by iterations) and seconds.
    pub checkpoint_every: u64,
    pub checkpoint_seconds: f64,
}

impl Job {
    /// This job as a whole run with its batch's settings: what a plan's line holds.
    pub fn planned(&self, batch: &Batch) -> PlannedRun {
        PlannedRun {
            name: self.name.clone(),
            out: self.dir.clone(),
            param: batch.param.to_string(),
            value: self.value,
            seed: self.seed,
            preset: batch.preset,
            config: self.config.clone(),
            env: batch.env.clone(),
            budget: batch.budget,
            eval_every: batch.eval_every,
            eval_episodes: batch.eval_episodes,
            test_first_seed: batch.test_first_seed,
            metrics: batch.metrics,
            policies: batch.policies,
            checkpoint_every: batch.checkpoint_every,
            checkpoint_seconds: batch.checkpoint_seconds,
        }
    }
}

/// Every job of every group as a run, in order: what `--plan` writes.
pub fn planned(groups: &[(&[Job], &Batch)]) -> Vec<PlannedRun> {
    groups.iter().flat_map(|(jobs, batch)| jobs.iter().map(|j| j.planned(batch))).collect()
}

/// A batch's runs checkpoint this often (seconds) unless told otherwise, so an interrupted
/// sweep or report loses at most this much of each running run.
pub const CHECKPOINT_SECONDS: f64 = 60.0;

/// Curves longer than this are thinned (every k-th iteration, and the last) before they are
/// stored: a plot cannot show more, and A2C's 39,000 iterations would make megabytes.
const CURVE_POINTS: usize = 2000;

fn thin<T: Clone>(v: Vec<T>) -> Vec<T> {
    if v.len() <= CURVE_POINTS {
        return v;
    }
    let k = v.len().div_ceil(CURVE_POINTS);
    let last = v.last().cloned();
    let mut out: Vec<T> = v.into_iter().step_by(k).collect();
    out.extend(last);
    out
}

/// Runs `jobs` on `threads` threads, each run on one thread; stops at the first failure. A run
/// whose directory already holds the result of the same config and budget is not run again, so
/// an interrupted batch resumes.
pub fn run_jobs(jobs: &[Job], batch: &Batch, threads: usize) -> Result<Vec<SweepRun>, String> {
    Ok(run_groups(&[(jobs, batch)], threads)?.pop().expect("one group"))
}

/// [`run_jobs`] for several groups at once, each with its own settings, from one queue (so no
/// core idles while a group's last run finishes); the runs come back per group, sorted by value,
/// then seed. Each job runs as its [`PlannedRun`], through [`run_planned`], as `run-job` runs a
/// plan's line.
pub fn run_groups(groups: &[(&[Job], &Batch)], threads: usize) -> Result<Vec<Vec<SweepRun>>, String> {
    let runs: Vec<(usize, PlannedRun, bool)> = groups
        .iter()
        .enumerate()
        .flat_map(|(g, (jobs, batch))| jobs.iter().map(move |j| (g, j.planned(batch), batch.json)))
        .collect();
    let done = run_queue(runs.len(), threads, |k| {
        let (g, run, json) = &runs[k];
        let (r, resumed) = run_planned(run, &run.out, 1)?;
        print_run(run, &r, resumed, *json);
        Ok((*g, r))
    })?;
    let mut out: Vec<Vec<SweepRun>> = groups.iter().map(|_| Vec::new()).collect();
    for (g, r) in done {
        out[g].push(r);
    }
    for runs in &mut out {
        runs.sort_by(|x, y| x.value.total_cmp(&y.value).then(x.summary.seed.cmp(&y.summary.seed)));
    }
    Ok(out)
}

/// A finished run's line: a JSON object with `--json`, else a sentence on stderr.
pub fn print_run(run: &PlannedRun, r: &SweepRun, resumed: bool, json: bool) {
    if json {
        println!(
            "{}",
            json!({ "run": { "name": run.name, "value": r.value, "summary": &r.summary }, "resumed": resumed })
        );
    } else {
        let s = &r.summary;
        eprintln!(
            "  {} ({}) {}{}: {} iterations in {:.1} s, best-episode 300 at {:?}, eval 300 at {:?}, final eval {:.1}",
            s.algo,
            s.preset,
            run.name,
            if resumed { " (already done)" } else { "" },
            s.iterations,
            s.train_seconds,
            s.first_iteration_max_300,
            s.first_iteration_eval_300,
            s.eval.as_ref().map_or(f64::NAN, |e| e.mean)
        );
    }
}

/// The file in a run's folder that holds its finished result (and the settings it ran with).
pub const RESULT_FILE: &str = "result.json";

/// The finished run stored in `dir` (its `result.json`), if there is one; an unreadable file is
/// an error naming it.
pub fn read_result(dir: &Path) -> Result<Option<SweepRun>, String> {
    let file = dir.join(RESULT_FILE);
    match fs::read_to_string(&file) {
        Ok(text) => {
            serde_json::from_str::<Stored>(&text).map(|s| Some(s.run)).map_err(|e| format!("{}: {e}", file.display()))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", file.display())),
    }
}

/// The file a finished run leaves in its directory: what it was, and what it measured.
#[derive(Serialize, Deserialize)]
struct Stored {
    /// The config as JSON text: compared as text, since numbers parsed back from JSON may
    /// differ in the last bit.
    config: String,
    budget: String,
    eval_every: u64,
    eval_episodes: u64,
    #[serde(default)]
    test_first_seed: u64,
    /// The training env as JSON (absent in runs stored before it was kept: the default env).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    env: Option<String>,
    run: SweepRun,
}

impl Stored {
    /// Whether this is the result of `run`'s settings.
    fn is_of(&self, run: &PlannedRun) -> bool {
        // As text (clippy's `== to_json()` would compare a String with a JSON value: never equal).
        let config: String = run.config.to_json().to_string();
        self.config == config
            && self.env.as_ref().is_none_or(|e| *e == serde_json::to_string(&run.env).expect("json"))
            && self.budget == format!("{:?}", run.budget)
            && self.eval_every == run.eval_every
            && self.eval_episodes == run.eval_episodes
            && self.test_first_seed == run.test_first_seed
    }
}

/// How far a run has got in `dir`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Its result is there, of the same settings: it is not run again.
    Finished,
    /// A checkpoint is there: a run continues from it (if it is of the same settings).
    Checkpointed,
    /// Nothing of it yet (or a result of other settings, which a run replaces).
    New,
}

/// The stored result of `run` in `dir`, if it finished there with the same settings.
fn finished(run: &PlannedRun, dir: &Path) -> Option<SweepRun> {
    let text = fs::read_to_string(dir.join(RESULT_FILE)).ok()?;
    serde_json::from_str::<Stored>(&text).ok().filter(|s| s.is_of(run)).map(|s| s.run)
}

/// How far `run` has got in `dir` (`run-job --status`).
pub fn state(run: &PlannedRun, dir: &Path) -> RunState {
    if finished(run, dir).is_some() {
        RunState::Finished
    } else if dir.join(checkpointing::FILE).exists() {
        RunState::Checkpointed
    } else {
        RunState::New
    }
}

/// Runs `run` into `dir` on `threads` threads (the same bits for any number), or returns its
/// stored result if it already finished there with the same settings (then `true`); a
/// checkpoint of the same run there is continued. Errors name the run.
pub fn run_planned(run: &PlannedRun, dir: &Path, threads: usize) -> Result<(SweepRun, bool), String> {
    run_in(run, dir, threads).map_err(|e| format!("{}: {e}", run.name))
}

fn run_in(run: &PlannedRun, dir: &Path, threads: usize) -> Result<(SweepRun, bool), String> {
    if let Some(stored) = finished(run, dir) {
        return Ok((stored, true));
    }
    let result_file = dir.join(RESULT_FILE);
    fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let checkpoint = dir.join(checkpointing::FILE);
    let opts = RunOptions {
        config: run.config.clone(),
        env: run.env.clone(),
        seed: run.seed,
        preset: run.preset,
        budget: run.budget,
        eval_every: run.eval_every,
        eval_episodes: run.eval_episodes,
        test_first_seed: run.test_first_seed,
        threads,
        progress: false,
        until_solved: false,
        stop_margin: 0.0,
        eval_stop: EvalStop::Bound,
        stop_streak: 1,
        gymnasium_check: None,
        checkpoint: Some(Checkpointing {
            path: checkpoint.clone(),
            every_iterations: run.checkpoint_every,
            every_seconds: run.checkpoint_seconds,
        }),
    };
    // A half-finished run of the same settings continues from its checkpoint; any other is
    // started again (saying why).
    let resume = checkpoint.exists().then(|| checkpointing::load(&checkpoint)).and_then(|loaded| {
        match loaded.and_then(|(core, p)| opts.matches(&core, &p).map(|()| (core, p))) {
            Ok(state) => Some(state),
            Err(why) => {
                eprintln!("  {}: not resuming ({why}); starting again", dir.display());
                None
            }
        }
    });
    let mut files = match &resume {
        Some((core, p)) => {
            eprintln!("  {}: resuming from its checkpoint at iteration {}", dir.display(), core.iteration);
            RunFiles::resume(dir, &p.files)?
        }
        None => RunFiles::create(dir, run.metrics, false)?,
    };
    let mut out = super::run::run(&opts, resume, &mut files)?;
    let save = |name: &str, file: &PolicyFile| fs::write(dir.join(name), file.to_json()).map_err(|e| e.to_string());
    finish(&opts, &mut out, run.policies.then_some(save))?;
    let summary = out.summary;
    fs::write(dir.join("summary.json"), serde_json::to_string_pretty(&summary).expect("json"))
        .map_err(|e| e.to_string())?;
    let stored = Stored {
        config: run.config.to_json().to_string(),
        budget: format!("{:?}", run.budget),
        eval_every: run.eval_every,
        eval_episodes: run.eval_episodes,
        test_first_seed: run.test_first_seed,
        env: Some(serde_json::to_string(&run.env).expect("json")),
        run: SweepRun { value: run.value, summary, curve: thin(out.curve) },
    };
    fs::write(&result_file, serde_json::to_string(&stored).expect("json")).map_err(|e| e.to_string())?;
    // The result is the run's record now; its checkpoint (megabytes) is not kept beside it.
    let _ = fs::remove_file(&checkpoint);
    Ok((stored.run, false))
}
