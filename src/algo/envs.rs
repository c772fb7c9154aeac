//! A pool of environments stepped in lock-step (their physics side by side over the threads,
//! `crate::par`), with automatic reset, episode bookkeeping and the seeds of training episodes.

use serde::{Deserialize, Serialize};

use super::metrics::EpisodeRecord;
use crate::env::{check_action, Action, BipedalWalker, EnvConfig, EnvError, Observation, Step};
use crate::hash::Fnv1a;
use crate::par;
use crate::random::splitmix64;

/// Seed of training episode `k` of a run seeded `run_seed`: always ≥ 2⁶³, so training never
/// meets an evaluation seed (evaluation uses 0, 1, 2, …).
pub fn training_episode_seed(run_seed: u64, k: u64) -> u64 {
    splitmix64(run_seed ^ splitmix64(k)) | (1 << 63)
}

/// What one env step produced.
pub struct PoolStep {
    pub step: Step,
    /// The observation the next action will see: `step.obs`, or the first observation of the
    /// next episode if this one ended.
    pub next_obs: Observation,
    /// Set when the episode ended here.
    pub finished: Option<EpisodeRecord>,
}

pub struct EnvPool {
    envs: Vec<BipedalWalker>,
    obs: Vec<Observation>,
    returns: Vec<f64>,
    lengths: Vec<u32>,
    /// Per env, the index of its current episode (its seed is that index's) and the actions
    /// taken since its reset: what rebuilds it bit for bit ([`EnvPool::snapshot`]).
    episodes: Vec<u64>,
    actions: Vec<Vec<Action>>,
    run_seed: u64,
    /// Episodes started so far (the next reset uses this index's seed).
    started: u64,
    finished: u64,
    pub global_step: u64,
}

/// Everything an [`EnvPool`] is, mid-episode included, for a checkpoint. An env is not stored
/// as physics state: it is rebuilt by resetting it with its episode's seed and replaying the
/// episode's actions, which the env's determinism makes exact; the observation's hash checks it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoolState {
    pub run_seed: u64,
    pub started: u64,
    pub finished: u64,
    pub global_step: u64,
    pub envs: Vec<EnvSlot>,
}

/// One env of a [`PoolState`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSlot {
    /// The current episode's index (seed: `training_episode_seed(run_seed, episode)`).
    pub episode: u64,
    /// The actions since its reset, in order.
    #[serde(with = "crate::b64::rows")]
    pub actions: Vec<Action>,
    /// The episode's return and length so far.
    pub episodic_return: f64,
    pub length: u32,
    /// FNV-1a of the current observation's bits, to check the replay.
    pub obs_hash: String,
}

fn obs_hash(obs: &Observation) -> String {
    let bytes: Vec<u8> = obs.iter().flat_map(|x| x.to_bits().to_le_bytes()).collect();
    Fnv1a::hex_of(&bytes)
}

impl EnvPool {
    pub fn new(config: &EnvConfig, count: usize, run_seed: u64) -> Result<Self, String> {
        if count == 0 {
            return Err("need at least one environment".into());
        }
        let mut pool = Self {
            envs: Vec::with_capacity(count),
            obs: Vec::with_capacity(count),
            returns: vec![0.0; count],
            lengths: vec![0; count],
            episodes: Vec::with_capacity(count),
            actions: vec![Vec::new(); count],
            run_seed,
            started: 0,
            finished: 0,
            global_step: 0,
        };
        for _ in 0..count {
            let mut env = BipedalWalker::try_new(config.clone())?;
            let obs = env.reset(training_episode_seed(run_seed, pool.started));
            pool.episodes.push(pool.started);
            pool.started += 1;
            pool.envs.push(env);
            pool.obs.push(obs);
        }
        Ok(pool)
    }

    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// Current observation of env `e`.
    pub fn obs(&self, e: usize) -> &Observation {
        &self.obs[e]
    }

    pub fn episodes_finished(&self) -> u64 {
        self.finished
    }

    /// Steps env `e`; on the episode's end, records it and resets the env with the next seed.
    pub fn step(&mut self, e: usize, action: &Action, iteration: u64) -> Result<PoolStep, EnvError> {
        let step = self.envs[e].step(action)?;
        let (finished, next_seed) = self.record(e, action, &step, iteration);
        let next_obs = match next_seed {
            Some(seed) => self.envs[e].reset(seed),
            None => step.obs,
        };
        self.obs[e] = next_obs;
        Ok(PoolStep { step, next_obs, finished })
    }

    /// Steps every env once, env `e` with `actions[e]`: the same as [`EnvPool::step`] for each
    /// env in order, with the physics of the steps and of the resets run side by side over the
    /// threads (`crate::par`). The bookkeeping (counters, records, the next episodes' seeds)
    /// goes in env order, so the results do not depend on the thread count. Refused as a whole,
    /// before anything changes, if an action is not finite.
    pub fn step_all(&mut self, actions: &[Action], iteration: u64) -> Result<Vec<PoolStep>, EnvError> {
        assert_eq!(actions.len(), self.len(), "step_all: one action per env");
        for a in actions {
            check_action(a)?;
        }
        let steps = par::map_mut(&mut self.envs, |e, env| env.step(&actions[e]));
        let steps: Vec<Step> = steps.into_iter().collect::<Result<_, _>>()?;
        let mut ends = Vec::with_capacity(steps.len());
        for (e, step) in steps.iter().enumerate() {
            ends.push(self.record(e, &actions[e], step, iteration));
        }
        let fresh = par::map_mut(&mut self.envs, |e, env| ends[e].1.map(|seed| env.reset(seed)));
        let mut out = Vec::with_capacity(steps.len());
        for (e, ((step, (finished, _)), fresh)) in steps.into_iter().zip(ends).zip(fresh).enumerate() {
            let next_obs = fresh.unwrap_or(step.obs);
            self.obs[e] = next_obs;
            out.push(PoolStep { step, next_obs, finished });
        }
        Ok(out)
    }

    /// The bookkeeping of env `e`'s step: its action kept, the counters moved on, and on the
    /// episode's end its record and the seed to reset it with (the env is not reset here).
    fn record(
        &mut self,
        e: usize,
        action: &Action,
        step: &Step,
        iteration: u64,
    ) -> (Option<EpisodeRecord>, Option<u64>) {
        self.actions[e].push(*action);
        self.global_step += 1;
        self.returns[e] += step.reward;
        self.lengths[e] += 1;
        if !(step.terminated || step.truncated) {
            return (None, None);
        }
        let finished = EpisodeRecord {
            episode: self.finished,
            global_step: self.global_step,
            iteration,
            episodic_return: self.returns[e],
            episodic_length: self.lengths[e],
            terminated: step.terminated,
        };
        self.finished += 1;
        self.returns[e] = 0.0;
        self.lengths[e] = 0;
        self.actions[e].clear();
        self.episodes[e] = self.started;
        let seed = training_episode_seed(self.run_seed, self.started);
        self.started += 1;
        (Some(finished), Some(seed))
    }
}

impl EnvPool {
    /// The pool as it stands, for a checkpoint.
    pub fn snapshot(&self) -> PoolState {
        PoolState {
            run_seed: self.run_seed,
            started: self.started,
            finished: self.finished,
            global_step: self.global_step,
            envs: (0..self.len())
                .map(|e| EnvSlot {
                    episode: self.episodes[e],
                    actions: self.actions[e].clone(),
                    episodic_return: self.returns[e],
                    length: self.lengths[e],
                    obs_hash: obs_hash(&self.obs[e]),
                })
                .collect(),
        }
    }

    /// Rebuilds a pool from a snapshot: each env reset with its episode's seed and its actions
    /// replayed. Refused if the state is inconsistent or a replay does not arrive at the
    /// observation the snapshot recorded (the env's code or `config` differ from the run's).
    pub fn restore(config: &EnvConfig, state: &PoolState) -> Result<Self, String> {
        if state.envs.is_empty() {
            return Err("the checkpoint's env pool has no environments".into());
        }
        let mut pool = Self {
            envs: Vec::with_capacity(state.envs.len()),
            obs: Vec::with_capacity(state.envs.len()),
            returns: Vec::with_capacity(state.envs.len()),
            lengths: Vec::with_capacity(state.envs.len()),
            episodes: Vec::with_capacity(state.envs.len()),
            actions: Vec::with_capacity(state.envs.len()),
            run_seed: state.run_seed,
            started: state.started,
            finished: state.finished,
            global_step: state.global_step,
        };
        for (e, slot) in state.envs.iter().enumerate() {
            if slot.episode >= state.started || slot.actions.len() != slot.length as usize {
                return Err(format!(
                    "env {e}: episode {} of {} started, {} actions for a length of {}: not a consistent env pool",
                    slot.episode,
                    state.started,
                    slot.actions.len(),
                    slot.length
                ));
            }
            let mut env = BipedalWalker::try_new(config.clone())?;
            let mut obs = env.reset(training_episode_seed(state.run_seed, slot.episode));
            for (t, a) in slot.actions.iter().enumerate() {
                let step = env.step(a).map_err(|err| format!("env {e}, replayed step {t}: {err}"))?;
                if step.terminated || step.truncated {
                    return Err(format!("env {e}: its episode ended at replayed step {t}, before the checkpoint"));
                }
                obs = step.obs;
            }
            if obs_hash(&obs) != slot.obs_hash {
                return Err(format!(
                    "env {e}: replaying its {} actions does not give the checkpoint's observation (the env or its \
                     config differ from the run's)",
                    slot.actions.len()
                ));
            }
            pool.envs.push(env);
            pool.obs.push(obs);
            pool.returns.push(slot.episodic_return);
            pool.lengths.push(slot.length);
            pool.episodes.push(slot.episode);
            pool.actions.push(slot.actions.clone());
        }
        Ok(pool)
    }
}
