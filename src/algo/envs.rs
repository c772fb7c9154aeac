//! A pool of environments stepped in lock-step (their physics side by side over the threads,
//! `crate::par`, and optionally in part elsewhere: [`RemoteEnvs`]), with automatic reset, episode
//! bookkeeping and the seeds of training episodes.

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

/// The physics of a pool's last envs, run somewhere else (the browser's helper workers): what
/// [`EnvPool::hand_over`] gives them to. Each `start_` starts the work and returns at once; its
/// `finish_` waits for it, so the pool steps its own envs in between. Results are in env order,
/// the bits of [`BipedalWalker::step`] and [`BipedalWalker::reset`] on those envs; an `Err` is a
/// transport failure (a worker that stopped answering), after which the pool is not usable.
pub trait RemoteEnvs: Send {
    /// How many envs it runs.
    fn count(&self) -> usize;
    /// Steps env `i` with `actions[i]` (the pool has checked that they are finite).
    fn start_step(&mut self, actions: &[Action]);
    fn finish_step(&mut self) -> Result<Vec<Step>, String>;
    /// Resets env `i` with `seeds[i]` where it is `Some`.
    fn start_reset(&mut self, seeds: &[Option<u64>]);
    fn finish_reset(&mut self) -> Result<Vec<Option<Observation>>, String>;
}

pub struct EnvPool {
    /// The envs whose physics runs here: the first `envs.len()` of the pool; the rest are
    /// `remote`'s.
    envs: Vec<BipedalWalker>,
    remote: Option<Box<dyn RemoteEnvs>>,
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
            remote: None,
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
        self.obs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }

    /// Hands the physics of envs `from..` to `remote`, which must hold those envs exactly as
    /// they stand: rebuilt from this pool's [`EnvPool::snapshot`] by [`rebuild_envs`]. The pool
    /// keeps everything else (observations, records, seeds), so its results do not change. Refused
    /// if `from` is 0 (env 0 stays here, for [`EnvPool::step`]) or the counts do not add up.
    pub fn hand_over(&mut self, from: usize, remote: Box<dyn RemoteEnvs>) -> Result<(), String> {
        if self.remote.is_some() {
            return Err("the pool's envs are already handed over".into());
        }
        if from == 0 || from >= self.len() || from + remote.count() != self.len() {
            return Err(format!(
                "handing envs {from}.. of {} over to a remote holding {}: env 0 stays, and the rest must add up",
                self.len(),
                remote.count()
            ));
        }
        self.envs.truncate(from);
        self.remote = Some(remote);
        Ok(())
    }

    /// How many envs run their physics here (the rest were handed over).
    pub fn local_envs(&self) -> usize {
        self.envs.len()
    }

    /// Current observation of env `e`.
    pub fn obs(&self, e: usize) -> &Observation {
        &self.obs[e]
    }

    pub fn episodes_finished(&self) -> u64 {
        self.finished
    }

    /// Steps env `e` (one that runs here); on the episode's end, records it and resets the env
    /// with the next seed.
    pub fn step(&mut self, e: usize, action: &Action, iteration: u64) -> Result<PoolStep, EnvError> {
        assert!(e < self.envs.len(), "EnvPool::step: env {e} was handed over; step_all steps it");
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
    /// threads (`crate::par`) and, for envs handed over, elsewhere at the same time. The
    /// bookkeeping (counters, records, the next episodes' seeds) goes in env order, so the results
    /// do not depend on the thread or worker count. Refused as a whole, before anything changes, if
    /// an action is not finite.
    pub fn step_all(&mut self, actions: &[Action], iteration: u64) -> Result<Vec<PoolStep>, String> {
        assert_eq!(actions.len(), self.len(), "step_all: one action per env");
        for a in actions {
            check_action(a).map_err(|e| e.to_string())?;
        }
        let here = self.envs.len();
        if let Some(r) = &mut self.remote {
            r.start_step(&actions[here..]);
        }
        let local = par::map_mut(&mut self.envs, |e, env| env.step(&actions[e]));
        let mut steps: Vec<Step> = local.into_iter().collect::<Result<_, _>>().map_err(|e| e.to_string())?;
        if let Some(r) = &mut self.remote {
            steps.extend(r.finish_step()?);
        }
        let mut ends = Vec::with_capacity(steps.len());
        for (e, step) in steps.iter().enumerate() {
            ends.push(self.record(e, &actions[e], step, iteration));
        }
        let seeds: Vec<Option<u64>> = ends.iter().map(|end| end.1).collect();
        if let Some(r) = &mut self.remote {
            if seeds[here..].iter().any(Option::is_some) {
                r.start_reset(&seeds[here..]);
            }
        }
        let mut fresh = par::map_mut(&mut self.envs, |e, env| seeds[e].map(|seed| env.reset(seed)));
        if let Some(r) = &mut self.remote {
            if seeds[here..].iter().any(Option::is_some) {
                fresh.extend(r.finish_reset()?);
            } else {
                fresh.extend(std::iter::repeat_n(None, seeds.len() - here));
            }
        }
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
        let rebuilt = rebuild_envs(config, state, 0..state.envs.len())?;
        let (envs, obs) = rebuilt.into_iter().unzip();
        Ok(Self {
            envs,
            remote: None,
            obs,
            returns: state.envs.iter().map(|s| s.episodic_return).collect(),
            lengths: state.envs.iter().map(|s| s.length).collect(),
            episodes: state.envs.iter().map(|s| s.episode).collect(),
            actions: state.envs.iter().map(|s| s.actions.clone()).collect(),
            run_seed: state.run_seed,
            started: state.started,
            finished: state.finished,
            global_step: state.global_step,
        })
    }
}

/// Envs `range` of a pool snapshot, rebuilt (reset with their episode's seed, their actions
/// replayed) with their current observations: what [`EnvPool::restore`] does for every env, and
/// what a worker that takes envs over ([`RemoteEnvs`]) does for its own. Refused as `restore`
/// refuses.
pub fn rebuild_envs(
    config: &EnvConfig,
    state: &PoolState,
    range: std::ops::Range<usize>,
) -> Result<Vec<(BipedalWalker, Observation)>, String> {
    let slots = state.envs.get(range.clone()).ok_or_else(|| {
        format!("envs {}..{} of a pool of {}: out of range", range.start, range.end, state.envs.len())
    })?;
    let mut out = Vec::with_capacity(slots.len());
    for (e, slot) in range.zip(slots) {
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
        out.push((env, obs));
    }
    Ok(out)
}
