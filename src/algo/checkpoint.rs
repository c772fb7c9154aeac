//! Checkpoint files: a run's whole training state, so that it resumes bit for bit (issue 14).
//! One format for the CLI and the browser: JSON, versioned and checksummed like policy files,
//! holding the config, the env, the seed, the milestones and the learner's state (the actor-
//! critic core's or Q-learning's). The envs are kept as their episodes' seeds and actions and
//! rebuilt by replay (`EnvPool::snapshot`).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::actor_critic::CoreState;
use super::config::Algo;
use super::policy_file::probe_versioned;
use super::q_learning::QState;
use super::solved::Milestones;
use crate::env::EnvConfig;
use crate::hash::Fnv1a;

pub const FORMAT: &str = "walker-lab-checkpoint";
/// 2: floats as base64 of their bits (`crate::b64`); 1 wrote them as JSON numbers.
pub const VERSION: u32 = 2;

/// The learner's part of a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LearnerState {
    ActorCritic(Box<CoreState>),
    QLearning(Box<QState>),
}

/// A run's whole state.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    pub format: String,
    pub version: u32,
    pub algo: Algo,
    /// The full config (`AlgoConfig::to_json`).
    pub config: Value,
    pub env: EnvConfig,
    pub seed: u64,
    pub global_step: u64,
    pub iteration: u64,
    pub milestones: Milestones,
    pub state: LearnerState,
    /// What the program driving the run keeps with it, opaque to the core: the CLI's summary so
    /// far, best policy and file lengths (`cli/checkpointing.rs`). A checkpoint from the CLI
    /// resumes in the page, which ignores this. Left out of the JSON when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run: Option<Value>,
    /// FNV-1a 64 (hex) of everything above but the format and version, as this build writes it.
    pub checksum: String,
}

/// The checksum of a checkpoint's content.
fn checksum(c: &Checkpoint) -> String {
    let content = (&c.algo, &c.config, &c.env, c.seed, c.global_step, c.iteration, &c.milestones, &c.state);
    let mut text = serde_json::to_string(&content).expect("checkpoints serialise");
    // The driver's part, when there is one, is covered too (a file without it sums as before).
    if let Some(run) = &c.run {
        text.push_str(&run.to_string());
    }
    Fnv1a::hex_of(text.as_bytes())
}

impl Checkpoint {
    /// A checkpoint of this content, with its format, version and checksum filled in.
    #[allow(clippy::too_many_arguments)] // the file's fields, spelled out
    pub(crate) fn new(
        algo: Algo,
        config: Value,
        env: EnvConfig,
        seed: u64,
        global_step: u64,
        iteration: u64,
        milestones: Milestones,
        state: LearnerState,
    ) -> Self {
        let mut c = Self {
            format: FORMAT.into(),
            version: VERSION,
            algo,
            config,
            env,
            seed,
            global_step,
            iteration,
            milestones,
            state,
            run: None,
            checksum: String::new(),
        };
        c.checksum = checksum(&c);
        c
    }

    /// The same checkpoint with the driver's part (`run`) set, sealed again.
    pub fn with_run(mut self, run: Value) -> Self {
        self.run = Some(run);
        self.reseal()
    }

    /// The same content with its checksum recomputed (for tests that need a consistent file
    /// whose content is wrong in another way).
    pub fn reseal(mut self) -> Self {
        self.checksum = checksum(&self);
        self
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("checkpoints serialise")
    }

    /// Parses and checks a checkpoint: format, version, shape and checksum. A corrupt,
    /// truncated or foreign file is refused saying which.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let probe = probe_versioned(text, "checkpoint", FORMAT, VERSION)?;
        let c: Checkpoint = serde_json::from_value(probe).map_err(|e| format!("checkpoint: {e}"))?;
        let want = checksum(&c);
        if c.checksum != want {
            return Err(format!("checkpoint is corrupt: its checksum is {}, its content's {want}", c.checksum));
        }
        Ok(c)
    }
}
