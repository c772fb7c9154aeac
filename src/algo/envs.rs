//! A pool of environments stepped in lock-step by one thread, with automatic reset, episode
//! bookkeeping and the seeds of training episodes.

use super::metrics::EpisodeRecord;
use crate::env::{Action, BipedalWalker, EnvConfig, EnvError, Observation, Step};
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
    run_seed: u64,
    /// Episodes started so far (the next reset uses this index's seed).
    started: u64,
    finished: u64,
    pub global_step: u64,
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
            run_seed,
            started: 0,
            finished: 0,
            global_step: 0,
        };
        for _ in 0..count {
            let mut env = BipedalWalker::try_new(config.clone())?;
            let obs = env.reset(training_episode_seed(run_seed, pool.started));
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
        self.global_step += 1;
        self.returns[e] += step.reward;
        self.lengths[e] += 1;
        let mut finished = None;
        let next_obs = if step.terminated || step.truncated {
            finished = Some(EpisodeRecord {
                episode: self.finished,
                global_step: self.global_step,
                iteration,
                episodic_return: self.returns[e],
                episodic_length: self.lengths[e],
                terminated: step.terminated,
            });
            self.finished += 1;
            self.returns[e] = 0.0;
            self.lengths[e] = 0;
            let obs = self.envs[e].reset(training_episode_seed(self.run_seed, self.started));
            self.started += 1;
            obs
        } else {
            step.obs
        };
        self.obs[e] = next_obs;
        Ok(PoolStep { step, next_obs, finished })
    }
}
