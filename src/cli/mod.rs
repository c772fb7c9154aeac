//! The CLI's subcommands, by theme.

pub mod bench;
pub mod env_cmds;
pub mod eval;
pub mod plot;
pub mod report;
pub mod sweep;
pub mod train;
