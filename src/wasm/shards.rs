//! One run's envs across several web workers: `EnvShard` (a helper worker's envs, served over
//! a `SharedArrayBuffer`) and `Trainer.shareEnvs` (the trainer's side, `RemoteEnvs`); between
//! training slices the helpers also take a share of an evaluation's episodes (`Trainer.evaluate`).
//!
//! Each helper has a buffer of its own: [`CONTROL_BYTES`] of `Int32` control words, then the
//! payload. The trainer writes a request (its op and payload), bumps `REQUEST` and notifies;
//! the helper, blocked in `Atomics.wait` on `REQUEST`, does it, writes the reply, sets `REPLY`
//! to the request's number and notifies. Steps and resets run the same wasm code on the same
//! envs as in one worker, and their bits cross the buffer unchanged, so a run is the same bit
//! for bit on one worker or several (`tests/node/shards.mjs`).

use std::cell::RefCell;

use js_sys::{Atomics, Int32Array, SharedArrayBuffer, Uint8Array};
use wasm_bindgen::prelude::*;

use super::{js_err, parse_json};
use crate::algo::envs::{rebuild_envs, PoolState, RemoteEnvs};
use crate::algo::policy_file::PolicyData;
use crate::algo::{evaluate, Policy};
use crate::env::bipedal_walker::{ACT_DIM, OBS_DIM};
use crate::env::{Action, BipedalWalker, EnvConfig, Observation, Step};

/// Bytes of control words at the start of each helper's buffer.
pub const CONTROL_BYTES: u32 = 32;
/// Bytes of a helper's buffer, control words and payload (a policy to evaluate, or the steps of
/// up to ~10,000 envs).
pub const BUFFER_BYTES: u32 = 1 << 20;
const REQUEST: u32 = 0; // the number of the newest request
const OP: u32 = 1;
const LEN: u32 = 2; // the request's payload bytes
const REPLY: u32 = 3; // the number of the request last answered
const REPLY_LEN: u32 = 4;
const STATUS: u32 = 5; // 0: done; 1: failed (the payload is the message)
const OP_STEP: i32 = 1;
const OP_RESET: i32 = 2;
const OP_STOP: i32 = 3;
const OP_EVAL: i32 = 4;
const STEP_BYTES: usize = OBS_DIM * 4 + 8 + 2;
/// How long the trainer waits for a helper before calling the run broken.
const TIMEOUT_MS: f64 = 30_000.0;

/// The bytes of the `SharedArrayBuffer` each helper needs (`Trainer.shareEnvs`).
#[wasm_bindgen(js_name = envShardBufferBytes)]
pub fn env_shard_buffer_bytes() -> u32 {
    BUFFER_BYTES
}

/// A helper's two views of its buffer.
struct Link {
    control: Int32Array,
    payload: Uint8Array,
}

impl Link {
    fn new(buffer: &SharedArrayBuffer) -> Result<Link, String> {
        if buffer.byte_length() != BUFFER_BYTES {
            return Err(format!("an env shard's buffer must be {BUFFER_BYTES} bytes, got {}", buffer.byte_length()));
        }
        Ok(Link {
            control: Int32Array::new_with_byte_offset_and_length(buffer, 0, CONTROL_BYTES / 4),
            payload: Uint8Array::new_with_byte_offset(buffer, CONTROL_BYTES),
        })
    }

    fn get(&self, word: u32) -> i32 {
        Atomics::load(&self.control, word).expect("an Int32Array on a SharedArrayBuffer")
    }

    fn put(&self, word: u32, value: i32) {
        Atomics::store(&self.control, word, value).expect("an Int32Array on a SharedArrayBuffer");
    }

    fn write(&self, bytes: &[u8]) -> Result<(), String> {
        if bytes.len() > self.payload.length() as usize {
            return Err(format!(
                "{} bytes do not fit an env shard's {}-byte buffer",
                bytes.len(),
                self.payload.length()
            ));
        }
        self.payload.subarray(0, bytes.len() as u32).copy_from(bytes);
        Ok(())
    }

    fn read(&self, len: i32) -> Vec<u8> {
        let mut out = vec![0u8; len.max(0) as usize];
        self.payload.subarray(0, out.len() as u32).copy_to(&mut out);
        out
    }

    /// The trainer's side: sends a request.
    fn request(&self, op: i32, payload: &[u8]) -> Result<(), String> {
        self.write(payload)?;
        self.put(OP, op);
        self.put(LEN, payload.len() as i32);
        Atomics::add(&self.control, REQUEST, 1).expect("Atomics.add");
        Atomics::notify(&self.control, REQUEST).expect("Atomics.notify");
        Ok(())
    }

    /// The helper's side: waits until a request is pending (returns its op and payload).
    fn next_request(&self) -> Result<(i32, Vec<u8>), JsError> {
        let seen = self.get(REPLY);
        while self.get(REQUEST) == seen {
            Atomics::wait(&self.control, REQUEST, seen).map_err(|e| JsError::new(&format!("{e:?}")))?;
        }
        Ok((self.get(OP), self.read(self.get(LEN))))
    }

    /// The helper's side: answers the pending request with its reply or, if it failed (or does
    /// not fit the buffer), with the reason.
    fn answer(&self, reply: Result<Vec<u8>, String>) {
        let (status, bytes) = match reply.and_then(|bytes| self.write(&bytes).map(|()| bytes)) {
            Ok(bytes) => (0, bytes.len()),
            Err(why) => {
                let why = why.into_bytes();
                let fits = &why[..why.len().min(self.payload.length() as usize)];
                let _ = self.write(fits);
                (1, fits.len())
            }
        };
        self.put(REPLY_LEN, bytes as i32);
        self.put(STATUS, status);
        self.put(REPLY, self.get(REQUEST));
        Atomics::notify(&self.control, REPLY).expect("Atomics.notify");
    }

    /// The trainer's side: waits for the reply to the newest request.
    fn reply(&self, who: usize) -> Result<Vec<u8>, String> {
        let want = self.get(REQUEST);
        loop {
            let got = self.get(REPLY);
            if got == want {
                break;
            }
            let r = Atomics::wait_with_timeout(&self.control, REPLY, got, TIMEOUT_MS)
                .map_err(|e| format!("env worker {who}: Atomics.wait is not allowed here ({e:?})"))?;
            if r == "timed-out" {
                return Err(format!("env worker {who} did not answer within {} s", TIMEOUT_MS / 1000.0));
            }
        }
        let body = self.read(self.get(REPLY_LEN));
        if self.get(STATUS) != 0 {
            return Err(format!("env worker {who}: {}", String::from_utf8_lossy(&body)));
        }
        Ok(body)
    }
}

fn encode_steps(steps: &[Step]) -> Vec<u8> {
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

fn decode_steps(bytes: &[u8], n: usize) -> Result<Vec<Step>, String> {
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
fn encode_seeds(seeds: &[Option<u64>]) -> Vec<u8> {
    seeds.iter().flat_map(|s| std::iter::once(s.is_some() as u8).chain(s.unwrap_or(0).to_le_bytes())).collect()
}

fn decode_seeds(bytes: &[u8]) -> Vec<Option<u64>> {
    bytes
        .chunks_exact(9)
        .map(|b| (b[0] != 0).then(|| u64::from_le_bytes(b[1..].try_into().expect("8 bytes"))))
        .collect()
}

fn encode_resets(obs: &[Option<Observation>]) -> Vec<u8> {
    let mut out = Vec::new();
    for o in obs {
        out.push(o.is_some() as u8);
        if let Some(o) = o {
            out.extend(o.iter().flat_map(|x| x.to_le_bytes()));
        }
    }
    out
}

fn decode_resets(bytes: &[u8], n: usize) -> Result<Vec<Option<Observation>>, String> {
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

/// A helper worker's envs: `new EnvShard(envConfigJson, poolJson, from, to)` rebuilds envs
/// `from..to` of the trainer's pool (its `envPoolJson()`), then `serve(buffer)` answers the
/// trainer's steps and resets until `Trainer.shareEnvs`' run stops it (it blocks the worker).
#[wasm_bindgen]
pub struct EnvShard {
    envs: Vec<BipedalWalker>,
    /// The run's env config, whose nominal env evaluations use.
    config: EnvConfig,
}

#[wasm_bindgen]
impl EnvShard {
    #[wasm_bindgen(constructor)]
    pub fn new(env_config: &str, pool: &str, from: u32, to: u32) -> Result<EnvShard, JsError> {
        let config: EnvConfig = serde_json::from_value(parse_json(env_config, "env config")?).map_err(js_err)?;
        let state: PoolState = serde_json::from_value(parse_json(pool, "env pool")?).map_err(js_err)?;
        let envs = rebuild_envs(&config, &state, from as usize..to as usize).map_err(js_err)?;
        Ok(EnvShard { envs: envs.into_iter().map(|(env, _)| env).collect(), config })
    }

    /// Answers requests on `buffer` until a stop; returns then. Throws if `buffer` is not an
    /// env shard's (see `envShardBufferBytes`).
    pub fn serve(&mut self, buffer: &SharedArrayBuffer) -> Result<(), JsError> {
        let link = Link::new(buffer).map_err(js_err)?;
        loop {
            let (op, body) = link.next_request()?;
            if op == OP_STOP {
                link.answer(Ok(Vec::new()));
                return Ok(());
            }
            link.answer(self.answer(op, &body));
        }
    }
}

/// A helper's last word when its wasm failed while serving (a trap, which `serve` cannot catch):
/// answers the pending request — or, if none is pending yet, the next one — as failed with
/// `message`, so that the run's worker stops with it at once instead of after its 30 s timeout.
/// For `www/shard.js`'s catch; it touches nothing but the buffer.
#[wasm_bindgen(js_name = envShardFailed)]
pub fn env_shard_failed(buffer: &SharedArrayBuffer, message: &str) -> Result<(), JsError> {
    let link = Link::new(buffer).map_err(js_err)?;
    link.next_request()?;
    link.answer(Err(message.to_string()));
    Ok(())
}

impl EnvShard {
    fn answer(&mut self, op: i32, body: &[u8]) -> Result<Vec<u8>, String> {
        match op {
            OP_STEP => {
                if body.len() != self.envs.len() * ACT_DIM * 4 {
                    return Err(format!("{} bytes of actions for {} envs", body.len(), self.envs.len()));
                }
                let mut steps = Vec::with_capacity(self.envs.len());
                for (env, a) in self.envs.iter_mut().zip(body.chunks_exact(ACT_DIM * 4)) {
                    let action: Action =
                        std::array::from_fn(|i| f32::from_le_bytes(a[i * 4..i * 4 + 4].try_into().expect("4 bytes")));
                    steps.push(env.step(&action).map_err(|e| e.to_string())?);
                }
                Ok(encode_steps(&steps))
            }
            OP_RESET => {
                let seeds = decode_seeds(body);
                if seeds.len() != self.envs.len() {
                    return Err(format!("{} seeds for {} envs", seeds.len(), self.envs.len()));
                }
                let obs: Vec<_> = self.envs.iter_mut().zip(seeds).map(|(env, s)| s.map(|s| env.reset(s))).collect();
                Ok(encode_resets(&obs))
            }
            OP_EVAL => {
                let (seeds, policy) = decode_eval(body)?;
                Ok(encode_returns(&evaluate_here(&policy, &self.config, seeds)?))
            }
            _ => Err(format!("unknown request {op}")),
        }
    }
}

/// An evaluation request: the first seed, the count, and the policy (`PolicyData` as JSON).
fn encode_eval(seeds: std::ops::Range<u64>, policy: &str) -> Vec<u8> {
    let mut out = seeds.start.to_le_bytes().to_vec();
    out.extend((seeds.end - seeds.start).to_le_bytes());
    out.extend(policy.as_bytes());
    out
}

fn decode_eval(bytes: &[u8]) -> Result<(std::ops::Range<u64>, Policy), String> {
    if bytes.len() < 16 {
        return Err("an evaluation request cut short".into());
    }
    let first = u64::from_le_bytes(bytes[..8].try_into().expect("8 bytes"));
    let count = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes"));
    let data: PolicyData = serde_json::from_slice(&bytes[16..]).map_err(|e| format!("the policy to evaluate: {e}"))?;
    Ok((first..first + count, data.to_policy()?))
}

fn encode_returns(returns: &[f64]) -> Vec<u8> {
    returns.iter().flat_map(|r| r.to_le_bytes()).collect()
}

fn decode_returns(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes"))).collect()
}

/// The returns of `policy`'s deterministic episodes on `seeds`, in the nominal env of `config`.
fn evaluate_here(policy: &Policy, config: &EnvConfig, seeds: std::ops::Range<u64>) -> Result<Vec<f64>, String> {
    let mut env = BipedalWalker::try_new(config.nominal())?;
    Ok(evaluate(policy, &mut env, seeds)?.into_iter().map(|e| e.ret).collect())
}

/// The returns of `policy` on `seeds`, in seed order: a block on each helper of `links` (link
/// ids, as `SharedEnvs` holds them), the first block here, side by side. The same numbers on
/// any number of helpers: each episode is computed whole by one of them.
pub(crate) fn evaluate_shared(
    policy: &Policy,
    config: &EnvConfig,
    seeds: std::ops::Range<u64>,
    links: &[usize],
) -> Result<Vec<f64>, String> {
    let n = seeds.end - seeds.start;
    let parts = (links.len() as u64 + 1).min(n.max(1));
    let cut = |k: u64| seeds.start + n * k / parts;
    let data = serde_json::to_string(&PolicyData::from_policy(policy)?).expect("a policy serialises");
    LINKS.with(|l| -> Result<Vec<f64>, String> {
        let l = l.borrow();
        let link = |h: usize| l[links[h]].as_ref().expect("a live link");
        for h in 1..parts as usize {
            link(h - 1).request(OP_EVAL, &encode_eval(cut(h as u64)..cut(h as u64 + 1), &data))?;
        }
        let mut out = evaluate_here(policy, config, cut(0)..cut(1))?;
        for h in 1..parts as usize {
            out.extend(decode_returns(&link(h - 1).reply(h)?));
        }
        Ok(out)
    })
}

thread_local! {
    /// The trainer's links to its helpers (JS values stay on this thread; `SharedEnvs` is `Send`
    /// for the core's sake and only names them).
    static LINKS: RefCell<Vec<Option<Link>>> = const { RefCell::new(Vec::new()) };
}

/// The trainer's side: envs `from..` of its pool, `counts[h]` of them on helper `h`.
pub(crate) struct SharedEnvs {
    pub(crate) links: Vec<usize>,
    counts: Vec<usize>,
    /// A request that could not be sent, reported by the matching `finish_`.
    failed: Option<String>,
}

impl SharedEnvs {
    pub(crate) fn new(buffers: &[SharedArrayBuffer], counts: Vec<usize>) -> Result<SharedEnvs, String> {
        let links: Vec<Link> = buffers.iter().map(Link::new).collect::<Result<_, _>>()?;
        let ids = LINKS.with(|l| {
            let mut l = l.borrow_mut();
            links
                .into_iter()
                .map(|link| {
                    l.push(Some(link));
                    l.len() - 1
                })
                .collect()
        });
        Ok(SharedEnvs { links: ids, counts, failed: None })
    }

    fn each<T>(&self, mut f: impl FnMut(usize, &Link) -> Result<T, String>) -> Result<Vec<T>, String> {
        LINKS.with(|l| {
            let l = l.borrow();
            self.links.iter().enumerate().map(|(h, &id)| f(h, l[id].as_ref().expect("a live link"))).collect()
        })
    }

    /// Ends the helpers' `serve`, without waiting (they can then be given other envs, or closed).
    fn stop(&self) {
        let _ = self.each(|_, link| link.request(OP_STOP, &[]));
    }
}

impl Drop for SharedEnvs {
    fn drop(&mut self) {
        self.stop();
        LINKS.with(|l| {
            for &id in &self.links {
                l.borrow_mut()[id] = None;
            }
        });
    }
}

impl RemoteEnvs for SharedEnvs {
    fn count(&self) -> usize {
        self.counts.iter().sum()
    }

    fn start_step(&mut self, actions: &[Action]) {
        let mut at = 0;
        let sent = self.each(|h, link| {
            let bytes: Vec<u8> =
                actions[at..at + self.counts[h]].iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
            at += self.counts[h];
            link.request(OP_STEP, &bytes)
        });
        self.failed = sent.err();
    }

    fn finish_step(&mut self) -> Result<Vec<Step>, String> {
        if let Some(why) = self.failed.take() {
            return Err(why);
        }
        Ok(self.each(|h, link| decode_steps(&link.reply(h + 1)?, self.counts[h]))?.into_iter().flatten().collect())
    }

    fn start_reset(&mut self, seeds: &[Option<u64>]) {
        let mut at = 0;
        let sent = self.each(|h, link| {
            let bytes = encode_seeds(&seeds[at..at + self.counts[h]]);
            at += self.counts[h];
            link.request(OP_RESET, &bytes)
        });
        self.failed = sent.err();
    }

    fn finish_reset(&mut self) -> Result<Vec<Option<Observation>>, String> {
        if let Some(why) = self.failed.take() {
            return Err(why);
        }
        Ok(self.each(|h, link| decode_resets(&link.reply(h + 1)?, self.counts[h]))?.into_iter().flatten().collect())
    }
}

/// How a pool of `envs` envs is shared by `workers` workers (the trainer's first): as evenly as
/// can be, the trainer's share the largest, each helper's within what its buffer holds. Fewer
/// workers than asked when there are fewer envs.
pub(crate) fn shares(envs: usize, workers: usize) -> Result<Vec<usize>, String> {
    let workers = workers.clamp(1, envs.max(1));
    let per = envs.div_ceil(workers);
    let max = (BUFFER_BYTES - CONTROL_BYTES) as usize / STEP_BYTES;
    if per > max {
        return Err(format!("{per} envs per worker: an env worker takes at most {max}"));
    }
    let mut out: Vec<usize> = (0..workers).map(|w| envs / workers + usize::from(w < envs % workers)).collect();
    out.retain(|&n| n > 0);
    Ok(out)
}
