//! Running the command-line binary from a test, and a fresh scratch directory per test.

use std::ffi::OsStr;
use std::path::PathBuf;
use std::process::{Command, Output};

/// `walker-lab ARGS…`, waited for.
pub fn wl<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_walker-lab")).args(args).output().expect("runs")
}

/// A scratch path for `name`, removed if a previous run left it: the test binary's name and
/// the process id keep test binaries and concurrent runs apart.
pub fn tmp(name: &str) -> PathBuf {
    let binary = module_path!().split("::").next().unwrap_or("test");
    let d = std::env::temp_dir().join(format!("walker-lab-{binary}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}
