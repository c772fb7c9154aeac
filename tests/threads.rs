//! A run on several threads is the run on one, bit for bit (issue 16 §2): the matrix products
//! split by rows and the envs stepped side by side (`walker_lab::par`, the native pool) change
//! no result, so the golden checksums that wasm also gives hold for 1, 2 and 8 threads.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::algo::{checksum_runs, training_checksum, AlgoConfig, Preset, Trainer};
use walker_lab::env::EnvConfig;
use walker_lab::par::with_threads;

include!("common/golden.rs");
include!("common/gemm_oracle.rs");

/// The pool of this test binary: 8 threads (on any machine; more threads than cores only
/// interleave), with the widest kernel, as the CLI runs. The tests take turns with it: the pool
/// runs one parallel step at a time, and a test that found it busy would run alone, unsplit.
fn install() -> std::sync::MutexGuard<'static, ()> {
    static TURN: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let turn = TURN.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    walker_lab::native::install_fastest_kernel();
    assert_eq!(walker_lab::native::install_threads(8), 8);
    turn
}

#[test]
fn training_on_1_2_and_8_threads_gives_the_golden_bits() {
    let _turn = install();
    for threads in [1, 2, 8] {
        for ((name, config, steps), want) in checksum_runs().into_iter().zip(GOLDEN_TRAINING) {
            let before = walker_lab::par::parallel_steps();
            let got = with_threads(threads, || training_checksum(&config, 1, steps).unwrap());
            assert_eq!(got, want, "{name} on {threads} threads");
            if threads > 1 && name != "q-learning-paper" {
                assert!(walker_lab::par::parallel_steps() > before, "{name}: nothing ran on {threads} threads");
            }
        }
    }
}

/// A longer PPO run (tuned: 16 envs, minibatches of 256, 128-128 networks; episodes end and
/// envs reset mid-rollout) on 1 and 2 threads: the same checkpoint, byte for byte.
#[test]
fn a_ppo_run_of_several_iterations_is_the_same_on_1_and_2_threads() {
    let _turn = install();
    let config = AlgoConfig::from_preset(
        walker_lab::algo::Algo::Ppo,
        Preset::Tuned,
        &serde_json::json!({ "rollout_steps": 64 }),
    )
    .expect("valid");
    let env = EnvConfig::default();
    let run = |threads| {
        with_threads(threads, || {
            let mut t = Trainer::new(&config, &env, 5).unwrap();
            let report = t.train(3 * 16 * 64).unwrap();
            assert!(!report.episodes.is_empty(), "episodes ended (and envs reset) during the run");
            t.checkpoint(&env, 5).unwrap().to_json()
        })
    };
    let one = run(1);
    assert!(one == run(2), "the checkpoints after 3 iterations differ between 1 and 2 threads");
}

/// The products split over 8 threads, on every shape class and on the training loop's own
/// shapes, against the naive loop.
#[test]
fn products_split_over_threads_sum_like_a_naive_loop() {
    let _turn = install();
    let before = walker_lab::par::parallel_steps();
    with_threads(8, || {
        check_gemm_against_naive_loop();
        check_transpose_against_definition();
        let mut rng = walker_lab::random::Rng::new(3);
        for (m, k, n) in
            [(256, 24, 128), (256, 128, 128), (256, 128, 4), (4096, 128, 1), (128, 256, 128), (24, 256, 128)]
        {
            let draw = |len: usize, rng: &mut walker_lab::random::Rng| -> Vec<f32> {
                (0..len).map(|_| (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 - 0.5).collect()
            };
            let (a, b, c0) = (draw(m * k, &mut rng), draw(k * n, &mut rng), draw(m * n, &mut rng));
            let mut want = c0.clone();
            naive_gemm(m, k, n, &a, &b, &mut want);
            let mut got = c0.clone();
            walker_lab::nn::kernels::gemm_acc(m, k, n, &a, &b, &mut got);
            assert!(got.iter().zip(&want).all(|(p, q)| p.to_bits() == q.to_bits()), "gemm_acc at {m}×{k}×{n}");
            let mut at = vec![0.0; m * k];
            for i in 0..m {
                for kk in 0..k {
                    at[kk * m + i] = a[i * k + kk];
                }
            }
            let mut got_t = c0.clone();
            walker_lab::nn::kernels::gemm_acc_at(m, k, n, &at, &b, &mut got_t);
            assert!(got_t.iter().zip(&want).all(|(p, q)| p.to_bits() == q.to_bits()), "gemm_acc_at at {m}×{k}×{n}");
        }
    });
    assert!(walker_lab::par::parallel_steps() > before, "no product was split");
}

/// A task that panics on a worker: the panic reaches the caller, and the pool goes on working.
#[test]
fn a_panic_on_a_worker_reaches_the_caller_and_the_pool_goes_on() {
    let _turn = install();
    let mut items: Vec<usize> = (0..64).collect();
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        with_threads(8, || walker_lab::par::map_mut(&mut items, |i, _| assert!(i != 40, "task 40 fails")))
    }));
    assert!(caught.is_err(), "the panic of task 40 was lost");
    let before = walker_lab::par::parallel_steps();
    let squares = with_threads(8, || walker_lab::par::map_mut(&mut items, |i, x| *x * i));
    assert_eq!(squares, (0..64).map(|i| i * i).collect::<Vec<_>>());
    assert!(walker_lab::par::parallel_steps() > before, "after the panic the pool ran the next step alone");
}

/// Envs handed over to another thread (`RemoteEnvs`, as the browser hands them to helper
/// workers) while the pool steps its own: the same run, byte for byte, and refusals that name
/// the counts.
#[test]
fn envs_handed_over_to_a_remote_give_the_same_run() {
    use std::sync::mpsc::{channel, Receiver, Sender};
    use walker_lab::algo::envs::{rebuild_envs, RemoteEnvs};
    use walker_lab::env::{Action, Observation, Step};

    enum Job {
        Step(Vec<Action>),
        Reset(Vec<Option<u64>>),
    }
    enum Done {
        Steps(Vec<Step>),
        Resets(Vec<Option<Observation>>),
    }
    /// Envs on a thread of their own, answering over channels.
    struct Remote {
        n: usize,
        jobs: Sender<Job>,
        done: Receiver<Done>,
    }
    impl RemoteEnvs for Remote {
        fn count(&self) -> usize {
            self.n
        }
        fn start_step(&mut self, actions: &[Action]) {
            self.jobs.send(Job::Step(actions.to_vec())).unwrap();
        }
        fn finish_step(&mut self) -> Result<Vec<Step>, String> {
            match self.done.recv().map_err(|e| e.to_string())? {
                Done::Steps(s) => Ok(s),
                Done::Resets(_) => Err("a reset's answer to a step".into()),
            }
        }
        fn start_reset(&mut self, seeds: &[Option<u64>]) {
            self.jobs.send(Job::Reset(seeds.to_vec())).unwrap();
        }
        fn finish_reset(&mut self) -> Result<Vec<Option<Observation>>, String> {
            match self.done.recv().map_err(|e| e.to_string())? {
                Done::Resets(r) => Ok(r),
                Done::Steps(_) => Err("a step's answer to a reset".into()),
            }
        }
    }
    fn hand_over(t: &mut Trainer, env: &EnvConfig, from: usize) {
        let pool = t.env_pool();
        let state = pool.snapshot();
        let mut envs: Vec<_> =
            rebuild_envs(env, &state, from..pool.len()).unwrap().into_iter().map(|(e, _)| e).collect();
        let (jobs, rx) = channel::<Job>();
        let (tx, done) = channel::<Done>();
        std::thread::spawn(move || {
            for job in rx {
                let answer = match job {
                    Job::Step(a) => Done::Steps(envs.iter_mut().zip(&a).map(|(e, a)| e.step(a).unwrap()).collect()),
                    Job::Reset(s) => Done::Resets(envs.iter_mut().zip(s).map(|(e, s)| s.map(|s| e.reset(s))).collect()),
                };
                if tx.send(answer).is_err() {
                    return;
                }
            }
        });
        let n = pool.len() - from;
        pool.hand_over(from, Box::new(Remote { n, jobs, done })).unwrap();
        assert_eq!(t.env_pool().local_envs(), from);
    }

    let _turn = install();
    let env = EnvConfig::default();
    let config = AlgoConfig::from_preset(walker_lab::algo::Algo::A2c, Preset::Tuned, &serde_json::json!({})).unwrap();
    let steps = 16 * 8 * 30; // episodes end and envs reset on both sides of the cut
    let core = |t: &Trainer| {
        let mut c = serde_json::to_value(t.checkpoint(&env, 4).unwrap()).unwrap();
        c.as_object_mut().unwrap().remove("checksum");
        c.to_string()
    };
    let mut one = Trainer::new(&config, &env, 4).unwrap();
    one.train(steps).unwrap();
    let mut shared = Trainer::new(&config, &env, 4).unwrap();
    hand_over(&mut shared, &env, 10);
    shared.train(steps).unwrap();
    assert_eq!(core(&shared), core(&one), "six envs on another thread: the same run");

    // Counts that do not add up, env 0 handed over, a second hand-over: refused, naming them.
    let mut t = Trainer::new(&config, &env, 4).unwrap();
    let (jobs, _) = channel();
    let (_, done) = channel();
    let err = t.env_pool().hand_over(0, Box::new(Remote { n: 16, jobs: jobs.clone(), done })).unwrap_err();
    assert!(err.contains("handing envs 0.. of 16 over to a remote holding 16"), "{err}");
    let (_, done) = channel();
    let err = t.env_pool().hand_over(8, Box::new(Remote { n: 7, jobs, done })).unwrap_err();
    assert!(err.contains("envs 8.. of 16 over to a remote holding 7"), "{err}");
    assert_eq!(t.env_pool().local_envs(), 16, "a refused hand-over changes nothing");
}
