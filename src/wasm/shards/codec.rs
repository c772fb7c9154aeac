//! What the payloads of the helpers' buffers hold (`link`): actions out, steps and resets back,
//! and an evaluation's request and returns, each in little-endian bytes that carry the values'
//! bits unchanged.

use crate::algo::policy_file::PolicyData;
use crate::algo::Policy;
use crate::env::bipedal_walker::OBS_DIM;
use crate::env::{Action, Observation, Step};

/// Bytes of one env's step in a reply: the observation, the reward, and the two flags.
pub(super) const STEP_BYTES: usize = OBS_DIM * 4 + 8 + 2;

/// Actions as their floats' bytes, env after env.
pub(super) fn encode_actions(actions: &[Action]) -> Vec<u8> {
    actions.iter().flatten().flat_map(|x| x.to_le_bytes()).collect()
}

pub(super) fn decode_actions(bytes: &[u8], n: usize) -> Result<Vec<Action>, String> {
    let each = std::mem::size_of::<Action>();
    if bytes.len() != n * each {
        return Err(format!("{} bytes of actions for {n} envs", bytes.len()));
    }
    Ok(bytes
        .chunks_exact(each)
        .map(|a| std::array::from_fn(|i| f32::from_le_bytes(a[i * 4..i * 4 + 4].try_into().expect("4 bytes"))))
        .collect())
}

pub(super) fn encode_steps(steps: &[Step]) -> Vec<u8> {
    let mut out = Vec::with_capacity(steps.len() * STEP_BYTES);
    for s in steps {
        out.extend(s.obs.iter().flat_map(|x| x.to_le_bytes()));
        out.extend(s.reward.to_le_bytes());
        out.push(s.terminated as u8);
        out.push(s.truncated as u8);
    }
    out
}

fn obs_of(bytes: &[u8]) -> Observation {
    std::array::from_fn(|i| f32::from_le_bytes(bytes[i * 4..i * 4 + 4].try_into().expect("4 bytes")))
}

pub(super) fn decode_steps(bytes: &[u8], n: usize) -> Result<Vec<Step>, String> {
    if bytes.len() != n * STEP_BYTES {
        return Err(format!("a step reply of {} bytes for {n} envs", bytes.len()));
    }
    Ok(bytes
        .chunks_exact(STEP_BYTES)
        .map(|b| Step {
            obs: obs_of(b),
            reward: f64::from_le_bytes(b[OBS_DIM * 4..OBS_DIM * 4 + 8].try_into().expect("8 bytes")),
            terminated: b[STEP_BYTES - 2] != 0,
            truncated: b[STEP_BYTES - 1] != 0,
        })
        .collect())
}

/// Seeds as a flag byte and 8 bytes each; observations as a flag byte and the observation.
pub(super) fn encode_seeds(seeds: &[Option<u64>]) -> Vec<u8> {
    seeds.iter().flat_map(|s| std::iter::once(s.is_some() as u8).chain(s.unwrap_or(0).to_le_bytes())).collect()
}

pub(super) fn decode_seeds(bytes: &[u8]) -> Vec<Option<u64>> {
    bytes
        .chunks_exact(9)
        .map(|b| (b[0] != 0).then(|| u64::from_le_bytes(b[1..].try_into().expect("8 bytes"))))
        .collect()
}

pub(super) fn encode_resets(obs: &[Option<Observation>]) -> Vec<u8> {
    let mut out = Vec::new();
    for o in obs {
        out.push(o.is_some() as u8);
        if let Some(o) = o {
            out.extend(o.iter().flat_map(|x| x.to_le_bytes()));
        }
    }
    out
}

pub(super) fn decode_resets(bytes: &[u8], n: usize) -> Result<Vec<Option<Observation>>, String> {
    let (mut out, mut at) = (Vec::with_capacity(n), 0);
    while out.len() < n {
        let flag = *bytes.get(at).ok_or("a reset reply cut short")?;
        at += 1;
        if flag == 0 {
            out.push(None);
        } else {
            let b = bytes.get(at..at + OBS_DIM * 4).ok_or("a reset reply cut short")?;
            out.push(Some(obs_of(b)));
            at += OBS_DIM * 4;
        }
    }
    Ok(out)
}

/// An evaluation request: the first seed, the count, and the policy (`PolicyData` as JSON).
pub(super) fn encode_eval(seeds: std::ops::Range<u64>, policy: &str) -> Vec<u8> {
    let mut out = seeds.start.to_le_bytes().to_vec();
    out.extend((seeds.end - seeds.start).to_le_bytes());
    out.extend(policy.as_bytes());
    out
}

pub(super) fn decode_eval(bytes: &[u8]) -> Result<(std::ops::Range<u64>, Policy), String> {
    if bytes.len() < 16 {
        return Err("an evaluation request cut short".into());
    }
    let first = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    let count = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    let data: PolicyData = serde_json::from_slice(&bytes[16..]).map_err(|e| format!("the policy to evaluate: {e}"))?;
    Ok((first..first + count, data.to_policy()?))
}

pub(super) fn encode_returns(returns: &[f64]) -> Vec<u8> {
    returns.iter().flat_map(|r| r.to_le_bytes()).collect()
}

pub(super) fn decode_returns(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect()
}
