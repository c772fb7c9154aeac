//! Environment subcommands: the heuristic controller, env throughput, the replay of
//! Gymnasium's trace, fidelity checks and the heuristic's CMA-ES re-tune.

use std::time::Instant;

use clap::Args;
use serde_json::json;
use walker_lab::env::bipedal_walker::{Action, Observation};
use walker_lab::env::episodes::{self, EpisodeReport, Summary};
use walker_lab::env::rng::RecordedDraws;
use walker_lab::env::{BipedalWalker, HeuristicParams};
use walker_lab::tune::SepCmaEs;

use super::args::{EnvArgs, SeedArg};
use super::parallel::{parallel_episodes, threads};
use super::print::{episode_line, print_summary};

/// Gymnasium's reference data (normal seed 0, hardcore seed 3), embedded for `replay`.
const FIXTURES: &str = include_str!("../../tests/fixtures/bipedal_fixtures.json");

#[derive(Args)]
pub struct HeuristicArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Use the re-tuned constants instead of Gymnasium's.
    #[arg(long)]
    pub tuned: bool,
    /// Constants from a JSON file (as written by tune-heuristic).
    #[arg(long, value_name = "FILE", conflicts_with = "tuned")]
    pub params: Option<String>,
    /// First seed, or `random` for a fresh block of terrains drawn from the OS (printed to
    /// stderr).
    #[arg(long, default_value = "0", value_parser = SeedArg::parse, allow_negative_numbers = true)]
    pub seed: SeedArg,
    /// Number of episodes (seeds seed..seed+episodes).
    #[arg(long, default_value_t = 100, value_parser = clap::value_parser!(u64).range(1..))]
    pub episodes: u64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Print every step, not just the summary of the first 60.
    #[arg(long)]
    pub all: bool,
    /// Replay this trace instead of the fixtures' heuristic ones: a JSON list of
    /// {"action": [4], "obs": [24]} recorded in Gymnasium's BipedalWalker-v3 from `reset(seed=0)`
    /// (the normal fixture's terrain), whose first action is the fixture's
    /// (`scripts/motor_load.py` writes them).
    #[arg(long, value_name = "FILE")]
    pub trace: Option<String>,
    /// Replay Box2D's own states one step at a time instead (`env::state_replay`): a recording
    /// written by `scripts/gymnasium_states.py`. Prints our one-step error by contact state and
    /// before falls, and the worst steps.
    #[arg(long, value_name = "FILE", conflicts_with = "trace")]
    pub states: Option<String>,
    /// With --states: replay our port's own episodes under the recorded actions instead of
    /// Box2D's, to measure what the teleport itself costs (the error floor).
    #[arg(long, requires = "states")]
    pub floor: bool,
    /// With --states: how many of the worst steps to list.
    #[arg(long, default_value_t = 10, requires = "states")]
    pub worst: usize,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// Heuristic episodes (seeds 0..n) and random-action episodes.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u64).range(1..))]
    pub episodes: u64,
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub env: EnvArgs,
    /// CMA-ES generations.
    #[arg(long, default_value_t = 60)]
    pub generations: usize,
    /// Candidates per generation.
    #[arg(long, default_value_t = 16)]
    pub population: usize,
    /// Training seeds are 10_000..10_000+n (never the evaluation seeds 0..100).
    #[arg(long, default_value_t = 24)]
    pub train_seeds: u64,
    /// Held-out evaluation episodes, seeds 0..n.
    #[arg(long, default_value_t = 100)]
    pub eval_episodes: u64,
    /// Search seed, or `random`: drawn from the OS and printed to stderr.
    #[arg(long, default_value = "1", value_parser = SeedArg::parse, allow_negative_numbers = true)]
    pub seed: SeedArg,
    /// Start from these constants (JSON file) instead of Gymnasium's.
    #[arg(long, value_name = "FILE")]
    pub start: Option<String>,
    /// Write the best constants here (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: Option<String>,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    #[arg(long)]
    pub json: bool,
}

pub fn load_params(path: &str) -> Result<HeuristicParams, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    serde_json::from_str(&text).map_err(|e| format!("{path}: not heuristic constants: {e}"))
}

pub fn heuristic(a: HeuristicArgs) -> Result<(), String> {
    let config = a.env.config()?;
    let (params, label) = match (&a.params, a.tuned) {
        (Some(p), _) => (load_params(p)?, "heuristic (from file)"),
        (None, true) => (HeuristicParams::tuned(), "heuristic --tuned"),
        (None, false) => (HeuristicParams::published(), "heuristic (Gymnasium's constants)"),
    };
    let first = a.seed.resolve()?;
    let end = first.checked_add(a.episodes).ok_or("--seed + --episodes overflows")?;
    let seeds: Vec<u64> = (first..end).collect();
    let reports =
        parallel_episodes(&config, &seeds, threads(), |env, seed| episodes::heuristic_episode(env, &params, seed));
    for r in &reports {
        if a.json {
            println!("{}", serde_json::to_string(r).expect("serialises"));
        } else {
            println!("{}", episode_line(r));
        }
    }
    print_summary(label, &Summary::of(&reports), a.json);
    Ok(())
}

/// The fixture's draws and its trace as (action, observation) pairs.
fn fixture(index: usize) -> (String, RecordedDraws, Vec<(Action, Observation)>) {
    let all: serde_json::Value = serde_json::from_str(FIXTURES).expect("embedded fixture parses");
    let entry = &all[index];
    let draws = RecordedDraws::from_json(&entry["rng_calls_in_order"]).expect("embedded draws parse");
    let trace = parse_trace(&entry["heuristic_trace_first_200"]).expect("embedded trace parses");
    (entry["env_id"].as_str().unwrap_or("?").to_string(), draws, trace)
}

/// A trace: a list of {"action": 4 numbers, "obs": 24 numbers}; an error names the step and field.
fn parse_trace(v: &serde_json::Value) -> Result<Vec<(Action, Observation)>, String> {
    fn floats<const N: usize>(v: &serde_json::Value, t: usize, key: &str) -> Result<[f32; N], String> {
        let list = v[key].as_array().ok_or_else(|| format!("step {t}: \"{key}\" is not a list"))?;
        let x: Vec<f32> = list
            .iter()
            .map(|x| x.as_f64().filter(|x| x.is_finite()).map(|x| x as f32))
            .collect::<Option<_>>()
            .ok_or_else(|| format!("step {t}: \"{key}\" holds a value that is not a finite number"))?;
        let n = x.len();
        x.try_into().map_err(|_| format!("step {t}: \"{key}\" has {n} numbers, not {N}"))
    }
    let steps = v.as_array().ok_or("a trace is a JSON list of steps")?;
    if steps.is_empty() {
        return Err("the trace has no steps".into());
    }
    steps.iter().enumerate().map(|(t, s)| Ok((floats(s, t, "action")?, floats(s, t, "obs")?))).collect()
}

/// Tolerances for "agreeing" with Box2D in the replay: joint angles within 0.1 rad, hull angle
/// within 0.02 rad; velocities are reported but not gated (justified in docs/PHYSICS.md).
const REPLAY_TOL: (f32, f32, f32) = (0.1, 0.02, f32::INFINITY);

pub fn replay(a: ReplayArgs) -> Result<(), String> {
    let config = a.env.config()?;
    if let Some(path) = &a.states {
        return super::state_replay::replay_states(&config.physics, path, a.floor, a.worst, a.json);
    }
    let given = match &a.trace {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("--trace {path}: {e}"))?;
            let v: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| format!("--trace {path}: not JSON: {e}"))?;
            Some(parse_trace(&v).map_err(|e| format!("--trace {path}: {e}"))?)
        }
        None => None,
    };
    for index in 0..if given.is_some() { 1 } else { 2 } {
        let (mut id, draws, mut trace) = fixture(index);
        if let (Some(t), Some(path)) = (&given, &a.trace) {
            (id, trace) = (path.clone(), t.clone());
        }
        let mut config = config.clone();
        config.hardcore = index == 1;
        let steps = episodes::replay_fixture(&config, &draws, &trace);
        let within = episodes::steps_within(&steps, REPLAY_TOL.0, REPLAY_TOL.1, REPLAY_TOL.2);
        let shown = if a.all { steps.len() } else { steps.len().min(60) };
        for s in &steps[..shown] {
            if a.json {
                println!("{}", json!({ "fixture": id, "step": s }));
            } else if s.t == 1 || s.t % 5 == 0 || a.all {
                println!(
                    "{id} t={:>3}  |Δ joint angle| {:.4}  |Δ hull angle| {:.4}  |Δ velocity| {:.4}  |Δ ray0| {:.4}",
                    s.t, s.joint_angle, s.hull_angle, s.velocity, s.height
                );
            }
        }
        if a.json {
            println!(
                "{}",
                json!({ "summary": "replay", "fixture": id, "steps_within_tolerance": within, "compared": steps.len(),
                "tolerance": { "joint_angle": REPLAY_TOL.0, "hull_angle": REPLAY_TOL.1, "velocity": REPLAY_TOL.2 } })
            );
        } else {
            println!(
                "{id}: {within} of {} steps within |Δ joint| ≤ {}, |Δ hull| ≤ {}, |Δ velocity| ≤ {} (obs units)",
                steps.len(),
                REPLAY_TOL.0,
                REPLAY_TOL.1,
                REPLAY_TOL.2
            );
        }
    }
    Ok(())
}

pub fn check(a: CheckArgs) -> Result<(), String> {
    let config = a.env.config()?;
    let (hip, knee) = episodes::motor_check(&config);
    let zero = episodes::zero_episode(&mut BipedalWalker::new(config.clone()), 0);
    let seeds: Vec<u64> = (0..a.episodes).collect();
    let random =
        Summary::of(&parallel_episodes(&config, &seeds[..seeds.len().min(30)], threads(), episodes::random_episode));
    let published = HeuristicParams::published();
    let heur = Summary::of(&parallel_episodes(&config, &seeds, threads(), |env, s| {
        episodes::heuristic_episode(env, &published, s)
    }));
    let replay: Vec<usize> = (0..2)
        .map(|i| {
            let (_, draws, trace) = fixture(i);
            let mut c = config.clone();
            c.hardcore = i == 1;
            episodes::steps_within(
                &episodes::replay_fixture(&c, &draws, &trace),
                REPLAY_TOL.0,
                REPLAY_TOL.1,
                REPLAY_TOL.2,
            )
        })
        .collect();
    let mut env = BipedalWalker::new(config.clone());
    let n = 20_000u32;
    let t = Instant::now();
    episodes::random_steps(&mut env, n, 1);
    let sps = n as f64 / t.elapsed().as_secs_f64();
    if a.json {
        println!(
            "{}",
            json!({ "summary": "check", "physics": config.physics, "motor_hip": hip, "motor_knee": knee,
            "zero_return": zero.ret, "zero_length": zero.length, "random_mean": random.mean, "random_length": random.mean_length,
            "replay_steps": replay, "heuristic": heur, "steps_per_second": sps })
        );
    } else {
        println!("motor check: hip {hip:.3} rad/s (Box2D 4.0), knee {knee:.3} rad/s (Box2D −6.0)");
        println!("zero action: return {:.1}, hull down at step {} (Box2D ≈ −92 after ~120)", zero.ret, zero.length);
        println!(
            "random actions: mean return {:.1} over {} episodes, mean length {:.0} (Box2D −106, ~400)",
            random.mean, random.episodes, random.mean_length
        );
        println!("replay: {} (normal) and {} (hardcore) steps within tolerance", replay[0], replay[1]);
        print_summary("published heuristic", &heur, false);
        println!("speed: {sps:.0} steps/s with random actions");
    }
    Ok(())
}

pub fn tune(a: TuneArgs) -> Result<(), String> {
    let config = a.env.config()?;
    if a.population < 4 || a.generations == 0 || a.train_seeds == 0 {
        return Err("need --population ≥ 4, --generations ≥ 1 and --train-seeds ≥ 1".into());
    }
    let start = match &a.start {
        Some(p) => load_params(p)?,
        None => HeuristicParams::published(),
    };
    let x0 = start.to_vec();
    let scale: Vec<f64> = x0.iter().map(|v| (0.15 * v.abs()).max(0.03)).collect();
    let seed = a.seed.resolve()?;
    let mut es = SepCmaEs::new(x0, scale, a.population, seed);
    let train: Vec<u64> = (10_000..10_000 + a.train_seeds).collect();
    let threads = a.threads.max(1);
    // Score: mean return capped at 330 (no credit for exploiting beyond a clean finish), plus
    // bonuses for episodes ≥ 300 and for reaching the finish, and a penalty for falls, so that
    // both goals (finish nearly always, score ≥ 300 often) pull together.
    let score = |reports: &[EpisodeReport]| {
        let s = Summary::of(reports);
        let capped = reports.iter().map(|r| r.ret.min(330.0)).sum::<f64>() / reports.len() as f64;
        capped + 100.0 * s.share_300 + 100.0 * s.share_finished - 50.0 * s.share_fell
    };
    let mut best = (f64::NEG_INFINITY, start);
    let t0 = Instant::now();
    for g in 0..a.generations {
        let gen = es.ask();
        let fitness: Vec<f64> = gen
            .iter()
            .map(|(_, x)| {
                let p = HeuristicParams::from_slice(x);
                score(&parallel_episodes(&config, &train, threads, |env, s| episodes::heuristic_episode(env, &p, s)))
            })
            .collect();
        es.tell(&gen, &fitness);
        let (i, &f) = fitness.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("population");
        if f > best.0 {
            best = (f, HeuristicParams::from_slice(&gen[i].1));
        }
        if a.json {
            println!(
                "{}",
                json!({ "generation": g, "best_score": f, "best_so_far": best.0, "sigma": es.sigma(), "seconds": t0.elapsed().as_secs_f64() })
            );
        } else {
            println!(
                "generation {g:>3}: best {f:>7.1}, best so far {:>7.1}, sigma {:.3}, {:.0} s",
                best.0,
                es.sigma(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    // Held-out evaluation on seeds never used in training.
    let eval: Vec<u64> = (0..a.eval_episodes).collect();
    let p = best.1;
    let summary =
        Summary::of(&parallel_episodes(&config, &eval, threads, |env, s| episodes::heuristic_episode(env, &p, s)));
    if let Some(out) = &a.out {
        let text = serde_json::to_string_pretty(&best.1).expect("serialises");
        std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))?;
    }
    if a.json {
        println!(
            "{}",
            json!({ "summary": "tune-heuristic", "seed": seed, "train_score": best.0, "params": best.1, "held_out": summary, "seconds": t0.elapsed().as_secs_f64() })
        );
    } else {
        println!("best constants: {}", serde_json::to_string(&best.1).expect("serialises"));
        print_summary("held-out seeds", &summary, false);
    }
    Ok(())
}
