//! Work split over threads, where an edge installed them, with results that do not depend on
//! how many there are.
//!
//! The core never starts a thread (the wasm build has none to start): it hands independent
//! pieces of work — the fixed chunks of a training pass (`nn::mlp::CHUNK_ROWS`), row blocks of
//! a matrix product, slices of the tanh layer, the envs of a pool — to [`map_mut`], which runs them on the installed [`Executor`] or, without one, in
//! a plain loop. Each piece writes only its own outputs with the same arithmetic either way, so
//! 1, 2 or 8 threads, natively or in wasm, give the same bits (`tests/threads.rs`).
//!
//! The native edge installs a pool of the machine's cores (`walker_lab::native::install_threads`).
//! [`with_threads`] caps how many of them the calling thread's work uses (1: serial), for a
//! sweep that already runs one run per core and for the tests that compare thread counts.

use std::cell::Cell;
use std::sync::{Mutex, OnceLock};

/// Runs the tasks of one parallel step on several threads.
pub trait Executor: Send + Sync {
    /// The threads that run tasks, the caller's included.
    fn threads(&self) -> usize;

    /// Runs `task(i)` for every `i` in `0..tasks`, each exactly once, on at most `width` threads
    /// (the caller's included), and returns when all have finished. A task's panic is resumed
    /// on the caller.
    fn run(&self, tasks: usize, width: usize, task: &(dyn Fn(usize) + Sync));

    /// Steps so far that ran on more than one thread (for tests that must see the split).
    fn parallel_steps(&self) -> u64;
}

static EXECUTOR: OnceLock<Box<dyn Executor>> = OnceLock::new();

thread_local! {
    /// The calling thread's cap on the threads its work uses.
    static WIDTH: Cell<usize> = const { Cell::new(usize::MAX) };
}

/// Installs `executor` for the rest of the process (once; later calls are ignored and return
/// false).
pub fn set_executor(executor: Box<dyn Executor>) -> bool {
    EXECUTOR.set(executor).is_ok()
}

/// The installed executor's threads (1 without one).
pub fn installed_threads() -> usize {
    EXECUTOR.get().map_or(1, |e| e.threads())
}

/// [`Executor::parallel_steps`] of the installed executor (0 without one).
pub fn parallel_steps() -> u64 {
    EXECUTOR.get().map_or(0, |e| e.parallel_steps())
}

/// How many threads the calling thread's work is split over: the installed executor's, capped by
/// [`with_threads`]; 1 without an executor.
pub fn threads() -> usize {
    WIDTH.with(|w| w.get()).min(installed_threads()).max(1)
}

/// Runs `f` with the calling thread's work split over at most `n` threads (at least 1).
pub fn with_threads<T>(n: usize, f: impl FnOnce() -> T) -> T {
    struct Restore(usize);
    impl Drop for Restore {
        fn drop(&mut self) {
            WIDTH.with(|w| w.set(self.0));
        }
    }
    let _restore = Restore(WIDTH.with(|w| w.replace(n.max(1))));
    f()
}

/// `f(i, &mut items[i])` for every item, in order, the items split into at most [`threads`]
/// contiguous runs, one per thread; the results in item order. With one thread (or one item) it
/// is the plain loop, so the results are those of the loop whatever the thread count.
pub fn map_mut<T: Send, R: Send>(items: &mut [T], f: impl Fn(usize, &mut T) -> R + Sync) -> Vec<R> {
    let width = threads().min(items.len());
    let executor = match EXECUTOR.get() {
        Some(e) if width > 1 => e,
        _ => return items.iter_mut().enumerate().map(|(i, t)| f(i, t)).collect(),
    };
    let per = items.len().div_ceil(width);
    // Each task takes its own run of items out of its slot: no two tasks touch the same item.
    type Slot<'a, T> = Mutex<Option<(usize, &'a mut [T])>>;
    let slots: Vec<Slot<T>> =
        items.chunks_mut(per).enumerate().map(|(c, run)| Mutex::new(Some((c * per, run)))).collect();
    let results: Vec<Mutex<Vec<R>>> = (0..slots.len()).map(|_| Mutex::new(Vec::new())).collect();
    executor.run(slots.len(), width, &|c| {
        let (first, run) = slots[c].lock().expect("slot").take().expect("each task runs once");
        let out: Vec<R> = run.iter_mut().enumerate().map(|(j, t)| f(first + j, t)).collect();
        *results[c].lock().expect("results") = out;
    });
    results.into_iter().flat_map(|r| r.into_inner().expect("results")).collect()
}

/// Splits `rows` rows of work costing `cost` in all (say multiply-adds) into contiguous blocks
/// for [`threads`] threads: block boundaries are multiples of `align`, and work under
/// `min_cost` is one block. Returns the blocks' first rows and the end (`rows`).
pub fn row_blocks(rows: usize, cost: usize, min_cost: usize, align: usize) -> Vec<usize> {
    let by_cost = cost.checked_div(min_cost).unwrap_or(usize::MAX);
    let parts = threads().min(by_cost).min(rows.div_ceil(align.max(1))).max(1);
    let per = rows.div_ceil(parts).div_ceil(align.max(1)) * align.max(1);
    let mut cuts: Vec<usize> = (0..rows).step_by(per.max(1)).collect();
    cuts.push(rows);
    cuts
}
