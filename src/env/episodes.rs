//! Whole episodes and the fidelity checks built on them: heuristic runs and their summary,
//! the zero-action and random baselines, the motor check, and the open-loop replay of
//! Gymnasium's recorded trace. Shared by the tests, the CLI and the wasm API.

use serde::{Deserialize, Serialize};

use super::bipedal_walker::{
    hull_speed, progress_reward, Action, BipedalWalker, EnvConfig, EnvError, Observation, FINISH_X, REWARD_THRESHOLD,
};
use super::heuristic::{Heuristic, HeuristicParams};
use super::physics::joint_limits;
use super::rng::{Draws, RecordedDraws};
use crate::hash::Fnv1a;
use crate::random::Rng;

/// What one episode did.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EpisodeReport {
    pub seed: u64,
    #[serde(rename = "return")]
    pub ret: f64,
    pub length: u32,
    pub final_x: f32,
    pub fell: bool,
    pub finished: bool,
    /// Steps after which each joint (hip 0, knee 0, hip 1, knee 1) was at or past its lower
    /// and its upper limit ([`AT_LIMIT`]). A gait that holds a hip against its limit most of
    /// the time seldom carries over to Box2D (`docs/PHYSICS.md`, *Gaits that lean on a limit*).
    pub limit_steps: [[u32; 2]; 4],
}

/// A joint within this much of a limit, or past it, is at that limit (rad).
pub const AT_LIMIT: f32 = 0.005;

/// Whether joint `j` (hip 0, knee 0, hip 1, knee 1) at `angle` is at its lower and at its upper
/// limit ([`AT_LIMIT`]): the one rule behind `EpisodeReport::limit_steps` and the training
/// penalties on a hip and a knee at a limit.
pub fn at_limit(j: usize, angle: f32) -> [bool; 2] {
    let [lo, hi] = joint_limits(j);
    [angle <= lo + AT_LIMIT, angle >= hi - AT_LIMIT]
}

/// How many of the two hips an observation shows at one of their limits: its entries 4 and 9
/// are the hips' angles, the same reading as `WalkerWorld::joint`.
pub fn hips_at_limit(obs: &Observation) -> u32 {
    joints_at_limit(obs, [(0, 4, 0.0), (2, 9, 0.0)])
}

/// How many of the two knees an observation shows at one of their limits: its entries 6 and 11
/// are the knees' angles plus 1 (Gymnasium's layout), read back by subtracting it. The sum and
/// the difference are rounded in f32, so an angle within about 1e-7 rad of the rule's threshold
/// may read the other way; nothing nearer to it than that is a different gait.
pub fn knees_at_limit(obs: &Observation) -> u32 {
    joints_at_limit(obs, [(1, 6, 1.0), (3, 11, 1.0)])
}

/// The part of a step's shaping reward earned by the hull's speed above `cap` (m/s), as the
/// observation after the step shows the speed: `progress_reward(v - cap)` when `v > cap`, else
/// 0. What the `speed_cap` knob takes from the learner's reward.
pub fn over_speed_reward(obs: &Observation, cap: f32) -> f64 {
    let over = hull_speed(obs) - cap;
    if over > 0.0 {
        progress_reward(over)
    } else {
        0.0
    }
}

/// The joints `(j, entry, offset)` at one of their limits, each read as `obs[entry] - offset`.
fn joints_at_limit(obs: &Observation, joints: [(usize, usize, f32); 2]) -> u32 {
    joints.into_iter().map(|(j, i, offset)| at_limit(j, obs[i] - offset).contains(&true) as u32).sum()
}

/// Runs one episode with `policy(obs) -> action` from `reset(seed)` to its end.
/// Panics on a non-finite action: for the scripted controllers, which never produce one.
pub fn run_episode(env: &mut BipedalWalker, seed: u64, policy: impl FnMut(&Observation) -> Action) -> EpisodeReport {
    try_run_episode(env, seed, policy).expect("the scripted controllers produce finite actions")
}

/// As [`run_episode`], but a non-finite action ends it with an error (learned policies).
pub fn try_run_episode(
    env: &mut BipedalWalker,
    seed: u64,
    mut policy: impl FnMut(&Observation) -> Action,
) -> Result<EpisodeReport, EnvError> {
    let mut obs = env.reset(seed);
    let mut ret = 0.0;
    let mut limit_steps = [[0u32; 2]; 4];
    loop {
        let action = policy(&obs);
        let step = env.step(&action)?;
        ret += step.reward;
        obs = step.obs;
        for (j, counts) in limit_steps.iter_mut().enumerate() {
            let [lower, upper] = at_limit(j, env.world().joint(j).0);
            counts[0] += lower as u32;
            counts[1] += upper as u32;
        }
        if step.terminated || step.truncated {
            let final_x = env.hull_position()[0];
            return Ok(EpisodeReport {
                seed,
                ret,
                length: env.steps(),
                final_x,
                fell: step.terminated && step.reward == super::bipedal_walker::FALL_REWARD,
                finished: final_x as f64 > FINISH_X,
                limit_steps,
            });
        }
    }
}

/// One heuristic episode (a fresh controller per episode).
pub fn heuristic_episode(env: &mut BipedalWalker, params: &HeuristicParams, seed: u64) -> EpisodeReport {
    let mut h = Heuristic::new(*params);
    run_episode(env, seed, |obs| h.act(obs))
}

/// Uniform random actions in [−1, 1]^4, drawn from a stream seeded by the episode seed.
pub fn random_episode(env: &mut BipedalWalker, seed: u64) -> EpisodeReport {
    let mut rng = Rng::new(seed ^ 0x005E_ED0F_AC71_0115);
    run_episode(env, seed, |_| std::array::from_fn(|_| rng.uniform(-1.0, 1.0) as f32))
}

pub fn zero_episode(env: &mut BipedalWalker, seed: u64) -> EpisodeReport {
    run_episode(env, seed, |_| [0.0; 4])
}

/// Mean, median and shares over a set of episodes.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub episodes: usize,
    pub mean: f64,
    pub median: f64,
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Share of episodes with a return ≥ 300 (`REWARD_THRESHOLD`).
    pub share_300: f64,
    pub share_fell: f64,
    pub share_finished: f64,
    pub mean_length: f64,
    pub mean_final_x: f64,
}

impl Summary {
    pub fn of(reports: &[EpisodeReport]) -> Self {
        let n = reports.len().max(1) as f64;
        let mut rets: Vec<f64> = reports.iter().map(|r| r.ret).collect();
        rets.sort_by(|a, b| a.total_cmp(b));
        let mean = rets.iter().sum::<f64>() / n;
        let median = match rets.len() {
            0 => 0.0,
            k if k % 2 == 1 => rets[k / 2],
            k => 0.5 * (rets[k / 2 - 1] + rets[k / 2]),
        };
        let share = |f: &dyn Fn(&EpisodeReport) -> bool| reports.iter().filter(|r| f(r)).count() as f64 / n;
        Summary {
            episodes: reports.len(),
            mean,
            median,
            std: (rets.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt(),
            min: rets.first().copied().unwrap_or(0.0),
            max: rets.last().copied().unwrap_or(0.0),
            share_300: share(&|r| r.ret >= REWARD_THRESHOLD),
            share_fell: share(&|r| r.fell),
            share_finished: share(&|r| r.finished),
            mean_length: reports.iter().map(|r| r.length as f64).sum::<f64>() / n,
            mean_final_x: reports.iter().map(|r| r.final_x as f64).sum::<f64>() / n,
        }
    }
}

/// The share of all the episodes' steps after which each joint (hip 0, knee 0, hip 1, knee 1)
/// was at its lower and its upper limit (`EpisodeReport::limit_steps`).
pub fn limit_shares(reports: &[EpisodeReport]) -> [[f64; 2]; 4] {
    let steps = reports.iter().map(|r| r.length as f64).sum::<f64>().max(1.0);
    std::array::from_fn(|j| {
        std::array::from_fn(|side| reports.iter().map(|r| r.limit_steps[j][side] as f64).sum::<f64>() / steps)
    })
}

/// Joint speeds one step after a full action from the spawn pose (spec §18):
/// `(hip speed after a = (1,0,0,0), knee speed after a = (0,−1,0,0))`, in rad/s.
pub fn motor_check(config: &EnvConfig) -> (f32, f32) {
    let mut env = BipedalWalker::new(config.clone());
    env.reset(0);
    let hip = env.step(&[1.0, 0.0, 0.0, 0.0]).expect("finite").obs[5] * 4.0;
    env.reset(0);
    let knee = env.step(&[0.0, -1.0, 0.0, 0.0]).expect("finite").obs[7] * 6.0;
    (hip, knee)
}

/// One step of the replay: our observation beside Gymnasium's.
#[derive(Clone, Debug, Serialize)]
pub struct ReplayStep {
    pub t: usize,
    /// max |Δ| over the four joint angles (obs 4, 6, 9, 11).
    pub joint_angle: f32,
    /// |Δ| of the hull angle (obs 0).
    pub hull_angle: f32,
    /// max |Δ| over hull velocities and joint speeds in observation units (obs 1–3, 5, 7, 10, 12).
    pub velocity: f32,
    /// |Δ| of the lidar's ray 0 fraction (hull height).
    pub height: f32,
}

/// Replays the actions of a fixture's `heuristic_trace_first_200` open-loop from the fixture's
/// start: its terrain and push through the recorded draws. Our reset corresponds to the trace's
/// t = 1 (see [`super::bipedal_walker`]), so our step k is compared with trace step k + 1.
pub fn replay_fixture(config: &EnvConfig, draws: &RecordedDraws, trace: &[(Action, Observation)]) -> Vec<ReplayStep> {
    let mut env = BipedalWalker::new(config.clone());
    let mut draws = draws.clone();
    let mut obs = env.reset_with(&mut draws);
    let mut out = Vec::with_capacity(trace.len());
    for (t, (action, want)) in trace.iter().enumerate() {
        if t > 0 {
            let step = env.step(action).expect("recorded actions are finite");
            obs = step.obs;
            if step.terminated {
                break;
            }
        }
        let d = |i: usize| (obs[i] - want[i]).abs();
        out.push(ReplayStep {
            t: t + 1,
            joint_angle: [4, 6, 9, 11].map(d).into_iter().fold(0.0, f32::max),
            hull_angle: d(0),
            velocity: [1, 2, 3, 5, 7, 10, 12].map(d).into_iter().fold(0.0, f32::max),
            height: d(14),
        });
    }
    out
}

/// How many leading replay steps keep every deviation within the given tolerances.
pub fn steps_within(replay: &[ReplayStep], joint: f32, hull: f32, velocity: f32) -> usize {
    replay.iter().take_while(|s| s.joint_angle <= joint && s.hull_angle <= hull && s.velocity <= velocity).count()
}

/// A fingerprint of a whole trajectory: FNV-1a over the bits of every observation and reward
/// of `steps` steps driven by the tuned heuristic from `reset(seed)` (resetting at episode
/// ends). Native and wasm builds must give the same value (tests assert one golden number).
pub fn trajectory_checksum(config: &EnvConfig, seed: u64, steps: u32) -> u64 {
    let mut env = BipedalWalker::new(config.clone());
    let mut h = Heuristic::new(HeuristicParams::tuned());
    let mut obs = env.reset(seed);
    let mut hash = Fnv1a::new();
    let mut mix = |bits: u64| hash.eat(&bits.to_le_bytes());
    for i in 0..steps {
        let step = env.step(&h.act(&obs)).expect("finite");
        for v in step.obs {
            mix(v.to_bits() as u64);
        }
        mix(step.reward.to_bits());
        obs = step.obs;
        if step.terminated || step.truncated {
            h.reset();
            obs = env.reset(seed + 1 + i as u64);
        }
    }
    hash.value()
}

/// `steps` steps of uniform random actions from `reset(0)`, resetting (seed + 1) at episode
/// ends: the throughput benchmark's workload, shared by the native and wasm benchmarks.
/// Returns the number of episodes begun.
pub fn random_steps(env: &mut BipedalWalker, steps: u32, action_seed: u64) -> u32 {
    let mut rng = Rng::new(action_seed);
    let mut episodes = 1;
    env.reset(0);
    for _ in 0..steps {
        let action: Action = std::array::from_fn(|_| rng.uniform(-1.0, 1.0) as f32);
        let step = env.step(&action).expect("finite");
        if step.terminated || step.truncated {
            env.reset(episodes as u64);
            episodes += 1;
        }
    }
    episodes
}
