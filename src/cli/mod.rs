//! The CLI: one file per subcommand (`train`, `sweep`, `report`, `run_job`, `eval`, `bench`, `env_cmds`, with
//! `state_replay` for `replay --states`), and the plumbing they share, which imports no command file: the shared flags (`args`), one
//! training run (`run`), a resumable batch of runs (`batch`), its plots and tables (`batch_outputs`) and its runs as a plan (`plan`), threads (`parallel`), text output
//! (`print`), SVG plots (`plot`) and scores in Gymnasium's own env (`gymnasium`).

pub mod args;
pub mod batch;
pub mod batch_outputs;
pub mod bench;
pub mod checkpointing;
pub mod env_cmds;
pub mod eval;
pub mod evaluation;
pub mod gymnasium;
pub mod interrupts;
pub mod parallel;
pub mod plan;
pub mod plot;
pub mod print;
pub mod report;
pub mod run;
pub mod run_files;
pub mod run_job;
pub mod state_replay;
pub mod sweep;
pub mod train;
