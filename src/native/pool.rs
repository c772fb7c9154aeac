//! The native thread pool behind `crate::par`: long-lived workers that spin briefly between
//! parallel steps and then sleep, so the many short steps of a training iteration (a row block
//! of a matrix product takes tens of microseconds) do not each pay for waking a thread.
//!
//! One parallel step runs at a time. A caller that finds the pool busy (another run's thread in a
//! sweep, an evaluation thread) runs its tasks itself: the same results, since tasks never
//! depend on where they run.

use std::any::Any;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, TryLockError};
use std::time::{Duration, Instant};

use crate::par::Executor;

/// How long an idle worker spins for the next step before it sleeps.
const SPIN: Duration = Duration::from_micros(200);

/// One parallel step as the workers see it. The task is borrowed from [`Pool::run`]'s caller,
/// who does not return before every worker that joined the step has left it.
#[derive(Clone, Copy)]
struct Step {
    task: *const (dyn Fn(usize) + Sync),
    tasks: usize,
    /// Workers that may join (the caller works too).
    helpers: usize,
    epoch: usize,
}

// SAFETY: the pointer is only dereferenced while the caller of `run` is blocked in it (see
// `Step`), and the closure it points to is `Sync`.
unsafe impl Send for Step {}

struct Shared {
    /// Bumped when a step is published; workers wait for it to change.
    epoch: AtomicUsize,
    step: Mutex<Option<Step>>,
    next: AtomicUsize,
    done: AtomicUsize,
    /// Workers inside the current step (joined and not yet left).
    active: AtomicUsize,
    joined: AtomicUsize,
    panic: Mutex<Option<Box<dyn Any + Send>>>,
    sleeping: Mutex<usize>,
    wake: Condvar,
}

/// A pool of `threads − 1` workers plus the calling thread.
pub struct Pool {
    threads: usize,
    parallel_steps: AtomicU64,
    shared: Arc<Shared>,
    busy: Mutex<()>,
}

impl Pool {
    /// A pool that runs steps on `threads` threads (the caller's included).
    pub fn new(threads: usize) -> Self {
        let threads = threads.max(1);
        let shared = Arc::new(Shared {
            epoch: AtomicUsize::new(0),
            step: Mutex::new(None),
            next: AtomicUsize::new(0),
            done: AtomicUsize::new(0),
            active: AtomicUsize::new(0),
            joined: AtomicUsize::new(0),
            panic: Mutex::new(None),
            sleeping: Mutex::new(0),
            wake: Condvar::new(),
        });
        for w in 1..threads {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name(format!("walker-lab-{w}"))
                .spawn(move || worker(&shared))
                .expect("start a worker thread");
        }
        Self { threads, parallel_steps: AtomicU64::new(0), shared, busy: Mutex::new(()) }
    }
}

/// `m`, locked; a panic while it was held (a task's, resumed on the caller) leaves nothing
/// half-done in these locks, so poisoning is ignored.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Claims and runs the step's tasks until none are left.
fn work(shared: &Shared, step: &Step) {
    loop {
        let i = shared.next.fetch_add(1, Ordering::AcqRel);
        if i >= step.tasks {
            return;
        }
        // SAFETY: see `Step`: the caller is blocked in `run` until this step's workers have left.
        let task = unsafe { &*step.task };
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| task(i))) {
            lock(&shared.panic).get_or_insert(p);
        }
        shared.done.fetch_add(1, Ordering::AcqRel);
    }
}

fn worker(shared: &Shared) {
    let mut seen = 0;
    loop {
        // Wait for a new step: spin a little, then sleep until woken.
        let started = Instant::now();
        let mut spins = 0u32;
        while shared.epoch.load(Ordering::Acquire) == seen {
            std::hint::spin_loop();
            spins += 1;
            if spins % 64 == 0 && started.elapsed() > SPIN {
                let mut sleeping = lock(&shared.sleeping);
                *sleeping += 1;
                while shared.epoch.load(Ordering::Acquire) == seen {
                    sleeping = shared.wake.wait(sleeping).expect("sleep lock");
                }
                *sleeping -= 1;
            }
        }
        seen = shared.epoch.load(Ordering::Acquire);
        // Join the step if it is still the one published and has room for another helper.
        let step = {
            let guard = lock(&shared.step);
            match *guard {
                Some(step) if step.epoch == seen && shared.joined.fetch_add(1, Ordering::AcqRel) < step.helpers => {
                    shared.active.fetch_add(1, Ordering::AcqRel);
                    step
                }
                _ => continue,
            }
        };
        work(shared, &step);
        shared.active.fetch_sub(1, Ordering::AcqRel);
    }
}

impl Executor for Pool {
    fn threads(&self) -> usize {
        self.threads
    }

    fn parallel_steps(&self) -> u64 {
        self.parallel_steps.load(Ordering::Relaxed)
    }

    fn run(&self, tasks: usize, width: usize, task: &(dyn Fn(usize) + Sync)) {
        let helpers = width.min(self.threads).min(tasks).saturating_sub(1);
        // A step whose task panicked poisons `busy` as the panic leaves `run`: that step is over,
        // so the pool is free again.
        let busy = match self.busy.try_lock() {
            _ if helpers == 0 => None,
            Ok(guard) => Some(guard),
            Err(TryLockError::Poisoned(p)) => Some(p.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        };
        let Some(_busy) = busy else {
            (0..tasks).for_each(task);
            return;
        };
        self.parallel_steps.fetch_add(1, Ordering::Relaxed);
        let s = &*self.shared;
        // SAFETY (lifetime erasure): `Step` documents why the borrow outlives its uses.
        let task: *const (dyn Fn(usize) + Sync + '_) = task;
        let task: *const (dyn Fn(usize) + Sync + 'static) = unsafe { std::mem::transmute(task) };
        s.next.store(0, Ordering::Release);
        s.done.store(0, Ordering::Release);
        s.joined.store(0, Ordering::Release);
        let epoch = s.epoch.load(Ordering::Acquire) + 1;
        let step = Step { task, tasks, helpers, epoch };
        *lock(&s.step) = Some(step);
        s.epoch.store(epoch, Ordering::Release);
        if *lock(&s.sleeping) > 0 {
            s.wake.notify_all();
        }
        work(s, &step);
        while s.done.load(Ordering::Acquire) < tasks {
            std::hint::spin_loop();
        }
        // No worker joins from here on, and none is left inside the step when `run` returns.
        *lock(&s.step) = None;
        while s.active.load(Ordering::Acquire) > 0 {
            std::hint::spin_loop();
        }
        let panic = lock(&s.panic).take();
        if let Some(p) = panic {
            resume_unwind(p);
        }
    }
}
