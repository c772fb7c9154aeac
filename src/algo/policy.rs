//! What a trained agent acts with — the Gaussian's mean action or the table's greedy one — and
//! its deterministic evaluation on seeds no training episode uses.

use super::normalizer::ObsNormalizer;
use super::q_learning::TabularPolicy;
use crate::env::bipedal_walker::ACT_DIM;
use crate::env::episodes::{self, EpisodeReport};
use crate::env::{Action, BipedalWalker, Observation};
use crate::nn::Mlp;

/// A trained agent's deterministic policy: the Gaussian's mean action, or the table's greedy one.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one policy per run, never in a hot collection
pub enum Policy {
    Gaussian { obs_norm: Option<ObsNormalizer>, actor: Mlp, log_std: Vec<f32> },
    Tabular(TabularPolicy),
}

impl Policy {
    pub fn act(&self, obs: &Observation) -> Action {
        match self {
            Policy::Gaussian { obs_norm, actor, .. } => {
                let mut x = *obs;
                if let Some(norm) = obs_norm {
                    norm.normalize(obs, &mut x);
                }
                let mean = actor.infer(&x, 1);
                let mut a = [0.0f32; ACT_DIM];
                a.copy_from_slice(&mean[..ACT_DIM]);
                a
            }
            Policy::Tabular(t) => t.act(obs),
        }
    }
}

/// Deterministic evaluation: one episode per seed with the policy's mean (or greedy) action.
/// Evaluation seeds are small numbers; training episodes never use them (see `envs`).
pub fn evaluate(
    policy: &Policy,
    env: &mut BipedalWalker,
    seeds: impl IntoIterator<Item = u64>,
) -> Result<Vec<EpisodeReport>, String> {
    seeds
        .into_iter()
        .map(|seed| {
            episodes::try_run_episode(env, seed, |obs| policy.act(obs))
                .map_err(|e| format!("evaluation on seed {seed}: the policy produced a bad action: {e}"))
        })
        .collect()
}

/// The first value that is not finite: a diverged policy (NaN weights, an overflowing
/// standard deviation) produces such actions, which training refuses before stepping.
pub(crate) fn first_nonfinite(xs: &[f32]) -> Option<f32> {
    xs.iter().copied().find(|a| !a.is_finite())
}
