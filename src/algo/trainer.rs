//! Any of the three learners behind one surface, which the CLI and the wasm API drive: train a
//! slice, change knobs mid-run, read the policy and where the run stands, including when it
//! first reached 300 ([`Milestones`]).

use super::a2c::A2c;
use super::checkpoint::{Checkpoint, LearnerState};
use super::config::AlgoConfig;
use super::envs::EnvPool;
use super::lens::GaeBatch;
use super::metrics::{Clock, TrainReport};
use super::policy::Policy;
use super::ppo::Ppo;
use super::q_learning::{QLearning, QTableStats};
use super::solved::Milestones;
use crate::env::EnvConfig;

/// A run in progress: its learner and its milestones.
pub struct Trainer {
    agent: Agent,
    milestones: Milestones,
}

enum Agent {
    QLearning(QLearning),
    A2c(A2c),
    Ppo(Ppo),
}

/// `$body` for whichever learner `$agent` holds, bound to `$a` (every learner has the same
/// small surface: `train_until`, `set_clock`, `set_config`, `config`, `policy`, the counters).
macro_rules! with_agent {
    ($agent:expr, $a:ident => $body:expr) => {
        match $agent {
            Agent::QLearning($a) => $body,
            Agent::A2c($a) => $body,
            Agent::Ppo($a) => $body,
        }
    };
}

impl Trainer {
    pub fn new(config: &AlgoConfig, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        env.validate()?;
        let agent = match config {
            AlgoConfig::QLearning(c) => Agent::QLearning(QLearning::new(c.clone(), env, seed)?),
            AlgoConfig::A2c(c) => Agent::A2c(A2c::new(c.clone(), env, seed)?),
            AlgoConfig::Ppo(c) => Agent::Ppo(Ppo::new(c.clone(), env, seed)?),
        };
        Ok(Self { agent, milestones: Milestones::default() })
    }

    /// Trains for (at least) `env_steps` more env steps: a slice of the run.
    pub fn train(&mut self, env_steps: u64) -> Result<TrainReport, String> {
        self.train_until(env_steps, u64::MAX)
    }

    /// As [`Trainer::train`], but also stops at the end of iteration `iterations`.
    pub fn train_until(&mut self, env_steps: u64, iterations: u64) -> Result<TrainReport, String> {
        let report = with_agent!(&mut self.agent, a => a.train_until(env_steps, iterations))?;
        self.milestones.observe(&report);
        Ok(report)
    }

    /// Gives the run a wall clock (seconds) for `sps`, `wall_time` and the timings.
    pub fn set_clock(&mut self, clock: Clock) {
        with_agent!(&mut self.agent, a => a.set_clock(clock))
    }

    /// Changes knobs mid-run, keeping the weights (refused as a whole if anything is invalid).
    pub fn set_config(&mut self, config: &AlgoConfig) -> Result<(), String> {
        with_agent!(&mut self.agent, a => a.set_config(config.clone().try_into()?))
    }

    pub fn config(&self) -> AlgoConfig {
        with_agent!(&self.agent, a => a.config.clone().into())
    }

    /// The deterministic (mean-action or greedy) policy, for evaluation, the viewer and files.
    pub fn policy(&self) -> Policy {
        with_agent!(&self.agent, a => a.policy())
    }

    pub fn global_step(&self) -> u64 {
        with_agent!(&self.agent, a => a.global_step())
    }

    /// The run's envs, for an edge that runs part of their physics in other workers
    /// ([`EnvPool::hand_over`]; the results stay the same).
    pub fn env_pool(&mut self) -> &mut EnvPool {
        with_agent!(&mut self.agent, a => a.env_pool())
    }

    /// Iterations finished (Q-learning: episodes).
    pub fn iteration(&self) -> u64 {
        with_agent!(&self.agent, a => a.iteration())
    }

    /// When training first reached 300, by the study's rule and by the 100-episode mean.
    pub fn milestones(&self) -> &Milestones {
        &self.milestones
    }

    /// Why the run stopped, if it diverged (a non-finite loss, gradient or parameter in A2C or
    /// PPO; Q-learning's updates of a bounded reward stay finite). It then trains no more.
    pub fn diverged(&self) -> Option<&str> {
        match &self.agent {
            Agent::QLearning(_) => None,
            Agent::A2c(a) => a.diverged(),
            Agent::Ppo(a) => a.diverged(),
        }
    }

    /// The run's whole state as a checkpoint (`env` and `seed` are the run's own).
    pub fn checkpoint(&self, env: &EnvConfig, seed: u64) -> Result<Checkpoint, String> {
        let config = self.config();
        let state = match &self.agent {
            Agent::QLearning(q) => LearnerState::QLearning(Box::new(q.state()?)),
            Agent::A2c(a) => LearnerState::ActorCritic(Box::new(a.state())),
            Agent::Ppo(a) => LearnerState::ActorCritic(Box::new(a.state())),
        };
        Ok(Checkpoint::new(
            config.algo(),
            config.to_json(),
            env.clone(),
            seed,
            self.global_step(),
            self.iteration(),
            self.milestones.clone(),
            state,
        ))
    }

    /// The run a checkpoint holds, ready to train on as if it had never stopped. Its config
    /// and env are validated as a new run's would be.
    pub fn from_checkpoint(c: &Checkpoint) -> Result<Self, String> {
        c.env.validate()?;
        let config = AlgoConfig::from_stored(c.algo, &c.config).map_err(|e| format!("checkpoint: {e}"))?;
        let seed = c.seed;
        let agent = match (config, &c.state) {
            (AlgoConfig::QLearning(q), LearnerState::QLearning(s)) => {
                Agent::QLearning(QLearning::restore(q, &c.env, s)?)
            }
            (AlgoConfig::A2c(a), LearnerState::ActorCritic(s)) => Agent::A2c(A2c::restore(a, &c.env, s)?),
            (AlgoConfig::Ppo(p), LearnerState::ActorCritic(s)) => Agent::Ppo(Ppo::restore(p, &c.env, s)?),
            (config, _) => {
                return Err(format!("checkpoint: a {} config with another algorithm's state", config.algo().name()))
            }
        };
        let t = Self { agent, milestones: c.milestones.clone() };
        if (t.global_step(), t.iteration()) != (c.global_step, c.iteration) {
            return Err(format!(
                "checkpoint: its counters (step {}, iteration {}) do not match its state's (step {}, iteration {}) for seed {seed}",
                c.global_step,
                c.iteration,
                t.global_step(),
                t.iteration()
            ));
        }
        Ok(t)
    }

    /// Keeps (or stops keeping) what GAE reads of each rollout, for [`Trainer::gae_batch`] (the
    /// page's λ lens). Q-learning has no GAE: a no-op there.
    pub fn keep_gae_batch(&mut self, on: bool) {
        match &mut self.agent {
            Agent::QLearning(_) => {}
            Agent::A2c(a) => a.keep_gae_batch(on),
            Agent::Ppo(a) => a.keep_gae_batch(on),
        }
    }

    /// What GAE read of the last rollout learned from, once kept; `None` for Q-learning.
    pub fn gae_batch(&self) -> Option<&GaeBatch> {
        match &self.agent {
            Agent::QLearning(_) => None,
            Agent::A2c(a) => a.gae_batch(),
            Agent::Ppo(a) => a.gae_batch(),
        }
    }

    /// Q-learning's table size; `None` for A2C / PPO.
    pub fn table_stats(&self) -> Option<QTableStats> {
        match &self.agent {
            Agent::QLearning(t) => Some(t.table().stats()),
            _ => None,
        }
    }
}
