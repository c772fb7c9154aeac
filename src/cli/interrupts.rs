//! Ctrl-C: the first SIGINT or SIGTERM asks every run to checkpoint and stop after its current
//! slice (`checkpointing.rs` writes the checkpoint), a second one kills.

use std::sync::atomic::{AtomicBool, Ordering};

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C (SIGINT) or SIGTERM has asked the runs to stop.
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    // Only async-signal-safe calls here: an atomic swap, signal() and raise().
    if INTERRUPTED.swap(true, Ordering::SeqCst) {
        // SAFETY: restoring the default action and re-raising are async-signal-safe.
        unsafe {
            libc::signal(sig, libc::SIG_DFL);
            libc::raise(sig);
        }
    }
}

/// The first SIGINT or SIGTERM sets [`interrupted`]; runs then checkpoint and stop after their
/// current slice. A second one ends the process at once.
pub fn catch_interrupts() {
    #[cfg(unix)]
    // SAFETY: the handler only touches an atomic and async-signal-safe libc calls.
    unsafe {
        let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, handler);
        libc::signal(libc::SIGTERM, handler);
    }
}
