//! The actor-critic core's whole state, for a checkpoint (`checkpoint.rs`), and how the core
//! is taken to it and back.

use serde::{Deserialize, Serialize};

use super::actor_critic::ActorCritic;
use super::envs::{EnvPool, PoolState};
use super::metrics::EpisodeRecord;
use super::normalizer::{ObsNormalizer, RewardScaler};
use super::rollout::RolloutBuffer;
use crate::env::EnvConfig;
use crate::nn::Adam;
use crate::random::Rng;

/// Everything a run of the core is, for a checkpoint: networks, optimisers, normalisers, the
/// env pool (mid-episode included), the rollout collected so far, the random stream and the
/// counters. The settings and the clock are not in it: the config is stored beside it, and the
/// clock is the resuming process's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoreState {
    pub iteration: u64,
    #[serde(with = "crate::b64::f32s")]
    pub actor_params: Vec<f32>,
    #[serde(with = "crate::b64::f32s")]
    pub actor_buffers: Vec<f32>,
    #[serde(with = "crate::b64::f32s")]
    pub log_std: Vec<f32>,
    #[serde(with = "crate::b64::f32s")]
    pub critic_params: Vec<f32>,
    #[serde(with = "crate::b64::f32s")]
    pub critic_buffers: Vec<f32>,
    pub actor_opt: Adam,
    pub log_std_opt: Adam,
    pub critic_opt: Adam,
    pub obs_norm: ObsNormalizer,
    pub reward_scaler: RewardScaler,
    pub pool: PoolState,
    #[serde(with = "crate::b64::f32s")]
    pub obs: Vec<f32>,
    pub buffer: RolloutBuffer,
    pub pending: Vec<EpisodeRecord>,
    pub rng: Rng,
    pub diverged: Option<String>,
}

impl ActorCritic {
    pub(super) fn state(&self) -> CoreState {
        let nets = &self.nets;
        CoreState {
            iteration: self.iteration,
            actor_params: nets.actor.net.params.clone(),
            actor_buffers: nets.actor.net.buffers.clone(),
            log_std: nets.actor.log_std.clone(),
            critic_params: nets.critic.params.clone(),
            critic_buffers: nets.critic.buffers.clone(),
            actor_opt: nets.actor_opt.clone(),
            log_std_opt: nets.log_std_opt.clone(),
            critic_opt: nets.critic_opt.clone(),
            obs_norm: self.obs_norm.clone(),
            reward_scaler: self.reward_scaler.clone(),
            pool: self.pool.snapshot(),
            obs: self.obs.clone(),
            buffer: self.buffer.clone(),
            pending: self.pending.clone(),
            rng: self.rng.clone(),
            diverged: self.diverged.clone(),
        }
    }

    pub(super) fn set_state(&mut self, env: &EnvConfig, s: &CoreState) -> Result<(), String> {
        let fits = |what: &str, got: usize, want: usize| {
            if got == want {
                Ok(())
            } else {
                Err(format!("the checkpoint's {what} has {got} values, the config's network {want}"))
            }
        };
        if s.pool.envs.len() != self.settings.num_envs {
            return Err(format!(
                "the checkpoint has {} envs, the config's num_envs is {}",
                s.pool.envs.len(),
                self.settings.num_envs
            ));
        }
        let nets = &mut self.nets;
        fits("actor", s.actor_params.len(), nets.actor.net.params.len())?;
        fits("actor's buffers", s.actor_buffers.len(), nets.actor.net.buffers.len())?;
        fits("log-std", s.log_std.len(), nets.actor.log_std.len())?;
        fits("critic", s.critic_params.len(), nets.critic.params.len())?;
        fits("critic's buffers", s.critic_buffers.len(), nets.critic.buffers.len())?;
        fits("observation batch", s.obs.len(), self.obs.len())?;
        nets.actor.net.params.clone_from(&s.actor_params);
        nets.actor.net.buffers.clone_from(&s.actor_buffers);
        nets.actor.log_std.clone_from(&s.log_std);
        nets.critic.params.clone_from(&s.critic_params);
        nets.critic.buffers.clone_from(&s.critic_buffers);
        nets.actor_opt = s.actor_opt.clone();
        nets.log_std_opt = s.log_std_opt.clone();
        nets.critic_opt = s.critic_opt.clone();
        self.obs_norm = s.obs_norm.clone();
        self.reward_scaler = s.reward_scaler.clone();
        self.pool = EnvPool::restore(env, &s.pool)?;
        self.obs.clone_from(&s.obs);
        self.buffer = s.buffer.clone();
        // The rollout's values are placeholders until the update fills them in.
        self.buffer.values = vec![f32::NAN; self.buffer.rewards.len()];
        self.pending.clone_from(&s.pending);
        self.rng = s.rng.clone();
        self.iteration = s.iteration;
        self.diverged.clone_from(&s.diverged);
        // The settings that the normalisers copy, as the config says.
        self.set_settings(self.settings.clone())
    }
}
