//! The CLI's subcommands, by theme.

pub mod env_cmds;
pub mod plot;
pub mod train;
