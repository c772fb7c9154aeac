//! A batch's runs as a plan (issue 17): one JSON object per line, each a whole run — its config,
//! env, seed, budget, evaluation and checkpoint settings, and where its output goes. `sweep` and
//! `report` write one with `--plan FILE` instead of running; `run-job FILE --index N` runs one
//! line, anywhere the binary runs (`scripts/ray_sweep.py` runs them all on a Ray cluster); and a
//! local batch runs the same `PlannedRun`s through the same function (`batch::run_planned`).
//!
//! A line's `out` is relative to the plan file's directory, so a plan and the runs under it move
//! together: copied elsewhere, or re-rooted on a worker with `run-job --out-root`.

use std::fs;
use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use walker_lab::algo::{Algo, AlgoConfig, Preset};
use walker_lab::env::EnvConfig;

use super::checkpointing::write_atomic;
use super::run::Budget;

/// What marks a line as a Walker Lab plan's, and its version.
pub const FORMAT: &str = "walker-lab-plan";
pub const VERSION: u32 = 1;

/// One run of a batch: everything it needs, nothing shared.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// Names the run in messages: its output directory below the batch's root.
    pub name: String,
    /// Its output directory (in a plan file: relative to the file's directory).
    pub out: PathBuf,
    /// The swept parameter and its value in this run (tables and plots group by them).
    pub param: String,
    pub value: f64,
    pub seed: u64,
    pub preset: Preset,
    pub config: AlgoConfig,
    pub env: EnvConfig,
    pub budget: Budget,
    pub eval_every: u64,
    pub eval_episodes: u64,
    /// The held-out evaluation's first seed.
    pub test_first_seed: u64,
    /// Also write metrics.jsonl, and the policy files.
    pub metrics: bool,
    pub policies: bool,
    /// Its checkpoint every this many iterations (0: not by iterations) and seconds (0: not by time).
    pub checkpoint_every: u64,
    pub checkpoint_seconds: f64,
}

/// A plan's line as it is written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Line {
    format: String,
    version: u32,
    name: String,
    out: PathBuf,
    param: String,
    value: f64,
    seed: u64,
    algo: Algo,
    preset: Preset,
    config: Value,
    env: EnvConfig,
    budget: Budget,
    eval_every: u64,
    eval_episodes: u64,
    test_first_seed: u64,
    metrics: bool,
    policies: bool,
    checkpoint_every: u64,
    checkpoint_seconds: f64,
}

impl PlannedRun {
    fn line(&self, out: PathBuf) -> Line {
        Line {
            format: FORMAT.into(),
            version: VERSION,
            name: self.name.clone(),
            out,
            param: self.param.clone(),
            value: self.value,
            seed: self.seed,
            algo: self.config.algo(),
            preset: self.preset,
            config: self.config.to_json(),
            env: self.env.clone(),
            budget: self.budget,
            eval_every: self.eval_every,
            eval_episodes: self.eval_episodes,
            test_first_seed: self.test_first_seed,
            metrics: self.metrics,
            policies: self.policies,
            checkpoint_every: self.checkpoint_every,
            checkpoint_seconds: self.checkpoint_seconds,
        }
    }

    fn from_line(l: Line) -> Result<Self, String> {
        if l.format != FORMAT {
            return Err(format!("format is {:?}, not {FORMAT:?}", l.format));
        }
        if l.version != VERSION {
            return Err(format!("version {} (this build reads version {VERSION})", l.version));
        }
        if l.out.as_os_str().is_empty() {
            return Err("out is empty".into());
        }
        if !l.value.is_finite() {
            return Err(format!("value {} is not a number", l.value));
        }
        if l.checkpoint_seconds.is_nan() || l.checkpoint_seconds < 0.0 {
            return Err(format!(
                "checkpoint_seconds {}: give 0 (not by time) or a number of seconds",
                l.checkpoint_seconds
            ));
        }
        if l.eval_episodes == 0 {
            return Err("eval_episodes is 0: a run evaluates on at least one episode".into());
        }
        match l.budget {
            Budget::Iterations(0) | Budget::Steps(0) => return Err("budget is 0".into()),
            _ => {}
        }
        l.env.validate().map_err(|e| format!("env: {e}"))?;
        let config = AlgoConfig::from_stored(l.algo, &l.config)?;
        Ok(Self {
            name: l.name,
            out: l.out,
            param: l.param,
            value: l.value,
            seed: l.seed,
            preset: l.preset,
            config,
            env: l.env,
            budget: l.budget,
            eval_every: l.eval_every,
            eval_episodes: l.eval_episodes,
            test_first_seed: l.test_first_seed,
            metrics: l.metrics,
            policies: l.policies,
            checkpoint_every: l.checkpoint_every,
            checkpoint_seconds: l.checkpoint_seconds,
        })
    }
}

/// Writes `runs` to `path` as a plan, each run's `out` relative to the file's directory (made if
/// missing); the file is replaced whole.
pub fn write(path: &Path, runs: &[PlannedRun]) -> Result<(), String> {
    let root = parent(path);
    fs::create_dir_all(&root).map_err(|e| format!("{}: {e}", root.display()))?;
    let mut text = String::new();
    for r in runs {
        let out = relative(&r.out, &root)?;
        text.push_str(&serde_json::to_string(&r.line(out)).expect("json"));
        text.push('\n');
    }
    write_atomic(path, &text)
}

/// `--plan FILE` of `sweep` and `report`: writes the plan and says how to run it.
pub fn write_for(path: &Path, runs: &[PlannedRun]) -> Result<(), String> {
    if runs.is_empty() {
        return Err(format!("--plan {}: no runs to plan", path.display()));
    }
    write(path, runs)?;
    let p = path.display();
    println!(
        "wrote a plan of {} runs to {p}: `walker-lab run-job {p} --index N` runs one (N from 0 to {}), `bash scripts/ray.sh scripts/ray_sweep.py {p}` runs them all on a Ray cluster",
        runs.len(),
        runs.len() - 1
    );
    Ok(())
}

/// Reads a plan; a bad line is refused by its number and what is wrong with it.
pub fn read(path: &Path) -> Result<Vec<PlannedRun>, String> {
    let text = fs::read_to_string(path).map_err(|e| format!("plan {}: {e}", path.display()))?;
    let mut runs = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = |e: String| format!("plan {} line {}: {e}", path.display(), i + 1);
        let mut de = serde_json::Deserializer::from_str(line);
        let l: Line = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            at(if field == "." { inner.to_string() } else { format!("{field}: {inner}") })
        })?;
        runs.push(PlannedRun::from_line(l).map_err(at)?);
    }
    if runs.is_empty() {
        return Err(format!("plan {}: no runs in it", path.display()));
    }
    let mut outs: Vec<&Path> = runs.iter().map(|r| r.out.as_path()).collect();
    outs.sort();
    if let Some(w) = outs.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!("plan {}: two runs write to {}", path.display(), w[0].display()));
    }
    Ok(runs)
}

/// The directory a plan's `out` paths are relative to: the file's own.
pub fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// `path` relative to `base`, both taken from the current directory and compared by their
/// components (no symlinks followed), with `..` where `path` is not below `base`.
pub fn relative(path: &Path, base: &Path) -> Result<PathBuf, String> {
    let cwd = std::env::current_dir().map_err(|e| format!("the current directory: {e}"))?;
    let (p, b) = (normalise(&cwd.join(path)), normalise(&cwd.join(base)));
    let common = p.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &p[common..] {
        out.push(c);
    }
    Ok(out)
}

/// An absolute path's components with `.` dropped and `..` applied.
fn normalise(path: &Path) -> Vec<std::ffi::OsString> {
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir | Component::RootDir | Component::Prefix(_) => {}
            Component::ParentDir => {
                out.pop();
            }
            Component::Normal(n) => out.push(n.to_os_string()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_go_up_and_down() {
        assert_eq!(relative(Path::new("a/b/c"), Path::new("a")).unwrap(), PathBuf::from("b/c"));
        assert_eq!(relative(Path::new("a/./b/../c"), Path::new("a/")).unwrap(), PathBuf::from("c"));
        assert_eq!(relative(Path::new("x/y"), Path::new("a/b")).unwrap(), PathBuf::from("../../x/y"));
        assert_eq!(relative(Path::new("/r/s"), Path::new("/r")).unwrap(), PathBuf::from("s"));
    }
}
