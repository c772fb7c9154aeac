//! Policy files: versioned, self-describing JSON (algorithm, preset, config, env, seed, steps
//! trained, observation normaliser, network layers and weights or the Q-table), with weights as
//! base64 little-endian f32 and an FNV-1a checksum, so that a corrupt, truncated or mismatched
//! file is refused with a clear message instead of acting strangely. The CLI and the browser
//! read and write the same format.

use base64::engine::general_purpose::STANDARD as B64;
use base64::Engine;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::normalizer::ObsNormalizer;
use super::q_learning::{Discretizer, QTable, TabularPolicy};
use super::{Algo, AlgoConfig, Policy, Preset, Trainer};
use crate::b64::f32_bytes;
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::EnvConfig;
use crate::hash::Fnv1a;
use crate::nn::{LayerSpec, Mlp};

pub const FORMAT: &str = "walker-lab-policy";
pub const VERSION: u32 = 1;

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyFile {
    pub format: String,
    pub version: u32,
    pub algo: Algo,
    pub preset: Option<Preset>,
    /// The algorithm's full config (as `AlgoConfig::to_json`).
    pub config: Value,
    pub env: EnvConfig,
    pub seed: u64,
    pub trained_steps: u64,
    pub iterations: u64,
    pub policy: PolicyData,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PolicyData {
    Gaussian {
        obs_norm: Option<ObsNormalizer>,
        inputs: usize,
        layers: Vec<LayerSpec>,
        /// base64 of the f32 parameters, little-endian.
        params: String,
        /// base64 of the batch-norm running statistics.
        buffers: String,
        log_std: Vec<f32>,
        /// FNV-1a 64 of the decoded params and buffers, hex.
        checksum: String,
    },
    Tabular {
        discretizer: Discretizer,
        actions: usize,
        rows: usize,
        /// base64 of the rows, sorted by key: key (u128 LE), entry count (u32 LE), then per
        /// entry action (u16 LE) and value (f32 LE).
        table: String,
        checksum: String,
    },
}

/// A versioned file's JSON (`what`: "policy file", "checkpoint"), once its format and version
/// are this build's; refused naming which is wrong, or that it is not JSON (truncated?).
pub(crate) fn probe_versioned(text: &str, what: &str, format: &str, version: u32) -> Result<Value, String> {
    let probe: Value =
        serde_json::from_str(text).map_err(|e| format!("not a {what} (invalid JSON, truncated?: {e})"))?;
    if probe.get("format").and_then(Value::as_str) != Some(format) {
        return Err(format!("not a {what}: \"format\" is not {format:?}"));
    }
    match probe.get("version").and_then(Value::as_u64) {
        Some(v) if v == version as u64 => Ok(probe),
        Some(v) => Err(format!("{what} version {v} is not supported (this build reads version {version})")),
        None => Err(format!("{what} has no version")),
    }
}

fn bytes_f32(b: &[u8], what: &str) -> Result<Vec<f32>, String> {
    crate::b64::bytes_f32(b).map_err(|e| format!("policy file: {what}: {e}"))
}

impl PolicyFile {
    /// Captures a trainer's current policy. Refuses a policy with non-finite weights.
    pub fn from_trainer(trainer: &Trainer, preset: Option<Preset>, env: &EnvConfig, seed: u64) -> Result<Self, String> {
        let config = trainer.config();
        Ok(Self {
            format: FORMAT.into(),
            version: VERSION,
            algo: config.algo(),
            preset,
            config: config.to_json(),
            env: env.clone(),
            seed,
            trained_steps: trainer.global_step(),
            iterations: trainer.iteration(),
            policy: PolicyData::from_policy(&trainer.policy())?,
        })
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("policy files serialise")
    }

    /// Parses and checks a file: format, version, config, shapes and checksum.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let probe = probe_versioned(text, "policy file", FORMAT, VERSION)?;
        let file: PolicyFile = serde_json::from_value(probe).map_err(|e| format!("policy file: {e}"))?;
        let config = file.algo_config()?;
        let kind_matches = matches!(
            (&file.policy, config.algo()),
            (PolicyData::Tabular { .. }, Algo::QLearning) | (PolicyData::Gaussian { .. }, Algo::A2c | Algo::Ppo)
        );
        if !kind_matches || config.algo() != file.algo {
            return Err(format!("policy file: the policy does not match its algorithm ({})", file.algo.name()));
        }
        file.env.validate().map_err(|e| format!("policy file: env: {e}"))?;
        file.policy()?;
        Ok(file)
    }

    pub fn algo_config(&self) -> Result<AlgoConfig, String> {
        AlgoConfig::from_stored(self.algo, &self.config).map_err(|e| format!("policy file: {e}"))
    }

    /// Decodes the policy, checking shapes, finiteness and the checksum.
    pub fn policy(&self) -> Result<Policy, String> {
        self.policy.to_policy()
    }
}

impl PolicyData {
    pub(crate) fn from_policy(policy: &Policy) -> Result<Self, String> {
        match policy {
            Policy::Gaussian { obs_norm, actor, log_std } => {
                if actor.params.iter().chain(log_std).any(|v| !v.is_finite()) {
                    return Err("the policy has non-finite weights (training diverged); not saved".into());
                }
                let (p, b) = (f32_bytes(&actor.params), f32_bytes(&actor.buffers));
                let checksum = Fnv1a::hex_of(&[p.as_slice(), b.as_slice()].concat());
                Ok(PolicyData::Gaussian {
                    obs_norm: obs_norm.clone(),
                    inputs: actor.inputs(),
                    layers: actor.layers().to_vec(),
                    params: B64.encode(p),
                    buffers: B64.encode(b),
                    log_std: log_std.clone(),
                    checksum,
                })
            }
            Policy::Tabular(t) => {
                let mut keys: Vec<&u128> = t.table.rows.keys().collect();
                keys.sort();
                let mut bytes = Vec::with_capacity(t.table.entries() * 6 + keys.len() * 20);
                for k in &keys {
                    let row = &t.table.rows[*k];
                    bytes.extend_from_slice(&k.to_le_bytes());
                    bytes.extend_from_slice(&(row.len() as u32).to_le_bytes());
                    for &(a, v) in row {
                        if !v.is_finite() {
                            return Err("the Q-table has non-finite values; not saved".into());
                        }
                        bytes.extend_from_slice(&a.to_le_bytes());
                        bytes.extend_from_slice(&v.to_le_bytes());
                    }
                }
                Ok(PolicyData::Tabular {
                    discretizer: t.discretizer.clone(),
                    actions: t.table.actions,
                    rows: keys.len(),
                    checksum: Fnv1a::hex_of(&bytes),
                    table: B64.encode(bytes),
                })
            }
        }
    }

    pub(crate) fn to_policy(&self) -> Result<Policy, String> {
        let decode =
            |s: &str, what: &str| B64.decode(s).map_err(|e| format!("policy file: {what} is not valid base64 ({e})"));
        match self {
            PolicyData::Gaussian { obs_norm, inputs, layers, params, buffers, log_std, checksum } => {
                let (p, b) = (decode(params, "params")?, decode(buffers, "buffers")?);
                if Fnv1a::hex_of(&[p.as_slice(), b.as_slice()].concat()) != *checksum {
                    return Err("policy file: the weights do not match their checksum (corrupt file)".into());
                }
                let mut actor = Mlp::new(*inputs, layers.clone()).map_err(|e| format!("policy file: layers: {e}"))?;
                if actor.inputs() != OBS_DIM || actor.outputs() != ACT_DIM || log_std.len() != ACT_DIM {
                    return Err(format!(
                        "policy file: the network must map {OBS_DIM} observations to {ACT_DIM} actions"
                    ));
                }
                let (p, b) = (bytes_f32(&p, "params")?, bytes_f32(&b, "buffers")?);
                if p.len() != actor.params.len() || b.len() != actor.buffers.len() {
                    return Err(format!(
                        "policy file: {} weights for a network that has {} (truncated or mismatched)",
                        p.len(),
                        actor.params.len()
                    ));
                }
                if p.iter().chain(&b).chain(log_std).any(|v| !v.is_finite()) {
                    return Err("policy file: non-finite weights".into());
                }
                if let Some(n) = obs_norm {
                    if n.stats.mean.len() != OBS_DIM || n.stats.m2.len() != OBS_DIM || n.clip.is_nan() || n.clip <= 0.0
                    {
                        return Err("policy file: the observation normaliser does not fit 24 observations".into());
                    }
                }
                actor.params = p;
                actor.buffers = b;
                Ok(Policy::Gaussian { obs_norm: obs_norm.clone(), actor, log_std: log_std.clone() })
            }
            PolicyData::Tabular { discretizer, actions, rows, table, checksum } => {
                let bytes = decode(table, "table")?;
                if Fnv1a::hex_of(&bytes) != *checksum {
                    return Err("policy file: the Q-table does not match its checksum (corrupt file)".into());
                }
                if discretizer.levels < 2 || discretizer.levels.pow(ACT_DIM as u32) != *actions {
                    return Err("policy file: the action count does not match the levels".into());
                }
                let mut q = QTable::new(*actions);
                let mut at = 0usize;
                let take = |at: &mut usize, n: usize| -> Result<&[u8], String> {
                    let s = bytes.get(*at..*at + n).ok_or("policy file: the Q-table is truncated")?;
                    *at += n;
                    Ok(s)
                };
                for _ in 0..*rows {
                    let key = u128::from_le_bytes(take(&mut at, 16)?.try_into().expect("16"));
                    let count = u32::from_le_bytes(take(&mut at, 4)?.try_into().expect("4")) as usize;
                    let mut row = Vec::with_capacity(count);
                    for _ in 0..count {
                        let a = u16::from_le_bytes(take(&mut at, 2)?.try_into().expect("2"));
                        let v = f32::from_le_bytes(take(&mut at, 4)?.try_into().expect("4"));
                        if a as usize >= *actions || !v.is_finite() {
                            return Err("policy file: a Q-table entry is out of range".into());
                        }
                        row.push((a, v));
                    }
                    q.rows.insert(key, row);
                }
                if at != bytes.len() {
                    return Err("policy file: trailing bytes after the Q-table".into());
                }
                Ok(Policy::Tabular(TabularPolicy { discretizer: discretizer.clone(), table: q }))
            }
        }
    }
}
