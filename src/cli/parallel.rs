//! Work across threads: episodes split by seed (each thread with its own env), deterministic
//! evaluation built on that, and a queue of whole runs, each on one thread.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use walker_lab::algo::{evaluate, Policy};
use walker_lab::env::episodes::EpisodeReport;
use walker_lab::env::{BipedalWalker, EnvConfig};

/// The machine's threads, for commands that use them all.
pub fn threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// Runs `run(env, seed)` for every seed on `threads` threads (each with its own env), each
/// thread taking the next seed when it is free (episodes differ in length: a fall ends one in a
/// few dozen steps, a walk lasts 1,600), results in seed order.
pub fn parallel_map<T: Send>(
    config: &EnvConfig,
    seeds: &[u64],
    threads: usize,
    run: impl Fn(&mut BipedalWalker, u64) -> T + Sync,
) -> Vec<T> {
    let done = queue(seeds.len(), threads, || BipedalWalker::new(config.clone()), |env, i| Ok(run(env, seeds[i])));
    let mut done = done.expect("the work cannot fail");
    done.sort_by_key(|&(i, _)| i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// Runs episodes for `seeds` on `threads` threads, in seed order.
pub fn parallel_episodes(
    config: &EnvConfig,
    seeds: &[u64],
    threads: usize,
    run: impl Fn(&mut BipedalWalker, u64) -> EpisodeReport + Sync,
) -> Vec<EpisodeReport> {
    parallel_map(config, seeds, threads, run)
}

/// Deterministic evaluation over `seeds`, split across threads (each with its own env).
pub fn evaluate_parallel(
    policy: &Policy,
    env: &EnvConfig,
    seeds: std::ops::Range<u64>,
    threads: usize,
) -> Result<Vec<EpisodeReport>, String> {
    env.validate()?;
    let seeds: Vec<u64> = seeds.collect();
    parallel_map(env, &seeds, threads, |e, seed| evaluate(policy, e, [seed]).map(|mut r| r.remove(0)))
        .into_iter()
        .collect()
}

/// Runs `work(i)` for every i in 0..n on `threads` threads, each taking the next index when it
/// is free; after a failure no new index starts, and a failure is returned. Results come in the
/// order the items finished.
pub fn run_queue<T: Send>(
    n: usize,
    threads: usize,
    work: impl Fn(usize) -> Result<T, String> + Sync,
) -> Result<Vec<T>, String> {
    Ok(queue(n, threads, || (), |_, i| work(i))?.into_iter().map(|(_, r)| r).collect())
}

/// The one work queue under both: `work(state, i)` for every i in 0..n on up to `threads`
/// threads, each with its own `state()` and taking the next index when it is free. After a
/// failure no new index starts, and the failure is returned; else each result with its index,
/// in the order they finished.
fn queue<S, T: Send>(
    n: usize,
    threads: usize,
    state: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize) -> Result<T, String> + Sync,
) -> Result<Vec<(usize, T)>, String> {
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, T)>> = Mutex::new(Vec::new());
    let failure: Mutex<Option<String>> = Mutex::new(None);
    let threads = threads.clamp(1, n.max(1));
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut st = state();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= n || failure.lock().expect("lock").is_some() {
                        break;
                    }
                    match work(&mut st, i) {
                        Ok(r) => results.lock().expect("lock").push((i, r)),
                        Err(e) => *failure.lock().expect("lock") = Some(e),
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e);
    }
    Ok(results.into_inner().expect("lock"))
}
