//! `bench`: environment steps/s, MLP forward + backward throughput, and whole-loop training
//! env steps/s for every algorithm × preset with where the time goes — all on one thread.

use std::time::Instant;

use clap::Args;
use serde_json::json;
use walker_lab::algo::{Algo, AlgoConfig, Preset, Timings, Trainer};
use walker_lab::env::{episodes, BipedalWalker, EnvConfig};
use walker_lab::nn::kernels::{gemm_acc, gemm_acc_at, BENCH_SHAPES};
use walker_lab::nn::{init_mlp, Adam, Init, LayerSpec, Mlp};
use walker_lab::random::Rng;

use super::args::EnvArgs;

#[derive(Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// What to measure: env, mlp, train or all.
    #[arg(long, default_value = "all", value_parser = ["env", "mlp", "train", "all"])]
    pub only: String,
    /// Environment steps to time.
    #[arg(long, default_value_t = 200_000, value_parser = clap::value_parser!(u64).range(1..=4_000_000_000))]
    pub steps: u64,
    /// Env steps of training per algorithm × preset (whole-episode presets run at least one
    /// iteration).
    #[arg(long, default_value_t = 40_000, value_parser = clap::value_parser!(u64).range(1..))]
    pub train_steps: u64,
    /// Time only this algorithm's training loops (q-learning, a2c or ppo).
    #[arg(long, value_parser = ["q-learning", "a2c", "ppo"])]
    pub algo: Option<String>,
    /// Time only this preset's training loops (paper or tuned).
    #[arg(long, value_parser = ["paper", "tuned"])]
    pub preset: Option<String>,
    /// Time each training loop this many times, each from a fresh agent, and report the best and
    /// the median (a shared machine's noise only ever slows a run down), 1..=100.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeat: u32,
    /// Threads for the training loops and the MLP figures (1: per core, the default). A run
    /// gives the same bits on any number; this measures how much faster it goes.
    #[arg(long, default_value_t = 1, value_parser = super::args::at_least_one)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

pub fn bench(a: BenchArgs) -> Result<(), String> {
    walker_lab::par::with_threads(a.threads, || bench_on_threads(a))
}

fn bench_on_threads(a: BenchArgs) -> Result<(), String> {
    let all = a.only == "all";
    if all || a.only == "env" {
        bench_env(&a)?;
    }
    if all || a.only == "mlp" {
        bench_mlp(a.json);
        bench_gemm(a.json);
    }
    if all || a.only == "train" {
        bench_train(&a)?;
    }
    Ok(())
}

fn bench_env(a: &BenchArgs) -> Result<(), String> {
    let config = a.env.config()?;
    let mut env = BipedalWalker::new(config.clone());
    let start = Instant::now();
    let resets = episodes::random_steps(&mut env, a.steps as u32, 12345) - 1;
    let secs = start.elapsed().as_secs_f64();
    // Resets alone, timed on their own.
    let t = Instant::now();
    let n_resets = 2000u64;
    for s in 0..n_resets {
        env.reset(s);
    }
    let reset_ms = t.elapsed().as_secs_f64() * 1000.0 / n_resets as f64;
    let sps = a.steps as f64 / secs;
    if a.json {
        println!(
            "{}",
            json!({ "bench": "env", "steps": a.steps, "seconds": secs, "steps_per_second": sps,
            "episodes": resets, "reset_ms": reset_ms, "physics": config.physics })
        );
    } else {
        println!(
            "env: {} steps with uniform random actions ({} resets) in {:.2} s: {:.0} steps/s, one thread",
            a.steps, resets, secs, sps
        );
        println!("env: reset {:.3} ms each (mean of {n_resets})", reset_ms);
    }
    Ok(())
}

/// Multiply-adds of one sample's forward pass through `net`'s linear layers.
fn forward_macs(net: &Mlp) -> u64 {
    net.layers()
        .iter()
        .map(|l| match *l {
            LayerSpec::Linear { inputs, outputs } => (inputs * outputs) as u64,
            _ => 0,
        })
        .sum()
}

fn bench_mlp(json_out: bool) {
    // The study's PPO actor (24→128→128→4, tanh) on minibatches of 64, and batch-1 inference.
    let layers = vec![
        LayerSpec::Linear { inputs: 24, outputs: 128 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 128, outputs: 128 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 128, outputs: 4 },
    ];
    let mut net = Mlp::new(24, layers).expect("valid");
    let mut rng = Rng::new(1);
    init_mlp(&mut net, Init::TorchDefault, 0.1, &mut rng);
    let batch = 64;
    let x: Vec<f32> = (0..batch * 24).map(|_| rng.normal() as f32).collect();
    let g: Vec<f32> = (0..batch * 4).map(|_| rng.normal() as f32).collect();
    let mut adam = Adam::new(net.params.len(), 1e-4);
    let reps = 4000;
    let macs = forward_macs(&net);
    // The backward pass does the weight gradient of every layer and the input gradient of all
    // but the first: 2 × forward − first layer.
    let backward_macs = 2 * macs - 24 * 128;

    // Warm up first (caches, the core's clock), so the first timed loop is not penalised.
    for _ in 0..reps / 4 {
        net.zero_grad();
        net.forward(&x, batch);
        net.backward_params(&g);
    }
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(net.forward(&x, batch));
    }
    let fwd = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        net.zero_grad();
        net.forward(&x, batch);
        net.backward_params(&g);
    }
    let fwd_bwd = t.elapsed().as_secs_f64() / reps as f64;
    let bwd = fwd_bwd - fwd;
    let t = Instant::now();
    for _ in 0..reps {
        adam.step(&mut net.params, &net.grads);
    }
    let opt = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    let one = &x[..24];
    for _ in 0..reps * 8 {
        std::hint::black_box(net.forward(one, 1));
    }
    let single = t.elapsed().as_secs_f64() / (reps * 8) as f64;
    let gmacs = |m: u64, s: f64| m as f64 * batch as f64 / s / 1e9;
    if json_out {
        println!(
            "{}",
            json!({ "bench": "mlp", "net": "24-128-128-4 tanh", "batch": batch,
                "forward_us": fwd * 1e6, "backward_us": bwd * 1e6, "adam_us": opt * 1e6, "single_forward_us": single * 1e6,
                "forward_gmacs": gmacs(macs, fwd), "backward_gmacs": gmacs(backward_macs, bwd),
                "samples_per_second_forward_backward": batch as f64 / fwd_bwd, "params": net.params.len() })
        );
    } else {
        println!(
            "mlp 24-128-128-4 tanh ({} params), minibatch {batch}: forward {:.1} µs ({:.1} GMAC/s), backward {:.1} µs ({:.1} GMAC/s), Adam step {:.1} µs; batch-1 forward {:.2} µs",
            net.params.len(),
            fwd * 1e6,
            gmacs(macs, fwd),
            bwd * 1e6,
            gmacs(backward_macs, bwd),
            opt * 1e6,
            single * 1e6
        );
        println!("mlp: {:.0} samples/s forward + backward", batch as f64 / fwd_bwd);
    }
}

fn bench_train(a: &BenchArgs) -> Result<(), String> {
    let env = a.env.config()?;
    let algos = match &a.algo {
        Some(name) => vec![Algo::parse(name)?],
        None => vec![Algo::QLearning, Algo::A2c, Algo::Ppo],
    };
    let presets = match &a.preset {
        Some(name) => vec![Preset::parse(name)?],
        None => vec![Preset::Paper, Preset::Tuned],
    };
    for &algo in &algos {
        for &preset in &presets {
            let config = AlgoConfig::preset(algo, preset);
            let mut runs =
                (0..a.repeat).map(|_| time_training(&config, &env, a.train_steps)).collect::<Result<Vec<_>, _>>()?;
            runs.sort_by(|x, y| y.sps().total_cmp(&x.sps()));
            let (best, median) = (&runs[0], runs[runs.len() / 2].sps());
            let share = |x: f64| 100.0 * x / best.secs;
            if a.json {
                println!(
                    "{}",
                    json!({ "bench": "train", "algo": algo.name(), "preset": preset.name(), "env_steps": best.steps,
                        "iterations": best.iterations, "seconds": best.secs, "env_steps_per_second": best.sps(),
                        "repeats": runs.len(), "median_env_steps_per_second": median,
                        "env_seconds": best.timings.env, "policy_seconds": best.timings.policy,
                        "update_seconds": best.timings.update })
                );
            } else {
                let of = if runs.len() > 1 {
                    format!(" (best of {}; median {median:.0})", runs.len())
                } else {
                    String::new()
                };
                println!(
                    "train {:<10} {:<5}: {:>7} env steps, {:>4} iterations in {:>6.2} s: {:>6.0} env steps/s{of} (env {:.0}%, acting {:.0}%, learning {:.0}%)",
                    algo.name(),
                    preset.name(),
                    best.steps,
                    best.iterations,
                    best.secs,
                    best.sps(),
                    share(best.timings.env),
                    share(best.timings.policy),
                    share(best.timings.update)
                );
            }
        }
    }
    Ok(())
}

/// One timed training loop from a fresh agent.
struct TrainTiming {
    steps: u64,
    iterations: u64,
    secs: f64,
    timings: Timings,
}

impl TrainTiming {
    fn sps(&self) -> f64 {
        self.steps as f64 / self.secs
    }
}

fn time_training(config: &AlgoConfig, env: &EnvConfig, train_steps: u64) -> Result<TrainTiming, String> {
    let mut t = Trainer::new(config, env, 1)?;
    let t0 = Instant::now();
    t.set_clock(Box::new(move || t0.elapsed().as_secs_f64()));
    let start = Instant::now();
    let mut timings = Timings::default();
    // Whole iterations only, each run to its end, so every step counted was also learned from
    // (the last iteration's update included).
    while t.global_step() < train_steps || t.iteration() == 0 {
        let r = t.train_until(u64::MAX / 2, t.iteration() + 1)?;
        for m in &r.iterations {
            timings += m.timings;
        }
    }
    Ok(TrainTiming { steps: t.global_step(), iterations: t.iteration(), secs: start.elapsed().as_secs_f64(), timings })
}

/// The matrix kernel alone on the products a minibatch of 64 makes in the study's PPO networks
/// (24→128→128→4 actor, →1 critic): best of 20 timings each, so the figure is the kernel's
/// speed, not the machine's noise.
fn bench_gemm(json_out: bool) {
    let mut rng = Rng::new(2);
    for (what, transposed, m, k, n) in BENCH_SHAPES {
        let a: Vec<f32> = (0..m * k).map(|_| rng.normal() as f32).collect();
        let b: Vec<f32> = (0..k * n).map(|_| rng.normal() as f32).collect();
        let mut c = vec![0.0f32; m * n];
        let reps = (4_000_000 / (m * k * n)).max(10);
        let mut best = f64::INFINITY;
        for _ in 0..20 {
            let t = Instant::now();
            for _ in 0..reps {
                if transposed {
                    gemm_acc_at(m, k, n, &a, &b, &mut c);
                } else {
                    gemm_acc(m, k, n, &a, &b, &mut c);
                }
                std::hint::black_box(&mut c);
            }
            best = best.min(t.elapsed().as_secs_f64() / reps as f64);
        }
        let gmacs = (m * k * n) as f64 / best / 1e9;
        if json_out {
            println!(
                "{}",
                json!({ "bench": "gemm", "what": what, "m": m, "k": k, "n": n, "us": best * 1e6, "gmacs": gmacs })
            );
        } else {
            println!("gemm {what:<34} ({m:>3}×{k:>3}×{n:>3}): {:>6.2} µs, {gmacs:>5.1} GMAC/s", best * 1e6);
        }
    }
}
