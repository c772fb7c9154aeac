//! The study's three algorithms, one file each, and what they share.
//!
//! - [`q_learning`]: tabular Q-learning on a discretised state.
//! - [`a2c`]: advantage actor-critic with GAE; [`ppo`]: proximal policy optimisation with GAE.
//!   Both are a config, presets and an `update` on one [`actor_critic`] core (networks,
//!   optimisers, normalisers, the env pool, the rollout buffer, collection, annealing, metrics).
//! - Shared pieces: [`rollout`] (buffer + GAE), [`lens`] (GAE at any λ on a kept rollout, for the page), [`normalizer`] (observations, rewards), [`envs`]
//!   (the environment pool and training seeds), [`nets`] (actor/critic configs), [`metrics`]
//!   (records and the run clock), [`solved`] (the 300 rules), [`policy`] (acting and
//!   evaluation), [`policy_file`].
//! - [`config`]: algorithm, preset and full config (presets + validated JSON overrides);
//!   [`trainer`]: any learner behind one surface; [`fingerprint`]: the golden training checksums.
//!
//! Every trainer is step-driven and resumable: `train(env_steps)` runs a slice and returns the
//! episodes and iterations it finished, so the CLI (run to the end) and a browser worker (a
//! slice per message) share one code path.

pub mod a2c;
pub mod actor_critic;
pub mod checkpoint;
pub mod config;
pub mod core_state;
pub mod envs;
pub mod fingerprint;
pub mod lens;
pub mod metrics;
pub mod nets;
pub mod normalizer;
pub mod policy;
pub mod policy_file;
pub mod ppo;
pub mod q_learning;
pub mod q_table;
pub mod rollout;
pub mod shared_config;
pub mod solved;
pub mod trainer;

pub use a2c::{A2c, A2cConfig};
pub use config::{Algo, AlgoConfig, Preset, STUDY_ALPHAS, STUDY_LAMBDAS};
pub use fingerprint::{checksum_runs, training_checksum};
pub use metrics::{Clock, EpisodeRecord, IterationMetrics, Timings, TrainReport};
pub use policy::{evaluate, Policy};
pub use ppo::{Ppo, PpoConfig};
pub use q_learning::{QLearning, QLearningConfig, QTableStats};
pub use solved::{
    cannot_solve, evaluate_in_blocks, solved, unlikely_to_solve, EvalStop, Milestones, Tally, EVAL_BLOCK,
    SOLVED_EPISODES, SOLVED_RETURN,
};
pub use trainer::Trainer;
