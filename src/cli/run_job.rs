//! `run-job`: one run of a plan (`sweep --plan`, `report --plan`; the format is `plan.rs`), the
//! way a local batch runs it (`batch::run_planned`): a finished run is not run again, a
//! checkpointed one continues. `--status` says how far each run has got instead. This is what
//! `scripts/ray_sweep.py` runs on a cluster's workers.

use std::path::{Path, PathBuf};

use clap::Args;
use serde_json::json;

use super::args::at_least_one;
use super::batch::{print_run, run_planned, state};
use super::plan::{self, PlannedRun};

#[derive(Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["index", "status"])))]
pub struct RunJobArgs {
    /// The plan file.
    pub plan: PathBuf,
    /// The run to do: its line in the plan, counting from 0.
    #[arg(long)]
    pub index: Option<usize>,
    /// Print each run's state instead: finished (not run again), checkpointed (continues from
    /// its checkpoint) or new.
    #[arg(long)]
    pub status: bool,
    /// Write under DIR instead of the plan file's directory (a worker's scratch directory; the
    /// run's `out` is kept below it).
    #[arg(long, value_name = "DIR")]
    pub out_root: Option<PathBuf>,
    /// Threads for this run: the same bits for any number.
    #[arg(long, default_value = "1", value_parser = at_least_one)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

/// Where a planned run's files go: its `out` below the root (`--out-root`, else the plan's directory).
fn run_dir(root: &Path, run: &PlannedRun) -> PathBuf {
    match run.out.strip_prefix("/") {
        Ok(rest) if root != Path::new("/") => root.join(rest),
        _ => root.join(&run.out),
    }
}

pub fn run_job(a: RunJobArgs) -> Result<(), String> {
    let runs = plan::read(&a.plan)?;
    let root = a.out_root.clone().unwrap_or_else(|| plan::parent(&a.plan));
    if a.status {
        let mut counts = [0usize; 3];
        for (i, run) in runs.iter().enumerate() {
            let dir = run_dir(&root, run);
            let s = state(run, &dir);
            // Finished, checkpointed, new: the enum's order.
            counts[s as usize] += 1;
            if a.json {
                println!("{}", json!({ "index": i, "name": run.name, "out": dir, "state": s }));
            } else {
                println!("{i}\t{}\t{}", serde_json::to_value(s).expect("json").as_str().expect("a name"), run.name);
            }
        }
        let [finished, checkpointed, new] = counts;
        if a.json {
            println!(
                "{}",
                json!({ "summary": "plan-status", "runs": runs.len(), "finished": finished, "checkpointed": checkpointed, "new": new })
            );
        } else {
            println!("{} runs: {finished} finished, {checkpointed} checkpointed, {new} new", runs.len());
        }
        return Ok(());
    }
    let index = a.index.expect("clap requires --index or --status");
    let Some(run) = runs.get(index) else {
        return Err(format!(
            "--index {index}: the plan {} has {} runs (indices 0 to {})",
            a.plan.display(),
            runs.len(),
            runs.len() - 1
        ));
    };
    // Ctrl-C or SIGTERM checkpoints the run and stops; the same command continues it.
    super::interrupts::catch_interrupts();
    let dir = run_dir(&root, run);
    let (result, resumed) = run_planned(run, &dir, a.threads)?;
    print_run(run, &result, resumed, a.json);
    if !a.json {
        println!("wrote {}", dir.display());
    }
    Ok(())
}
