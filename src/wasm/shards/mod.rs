//! One run's envs across several web workers: `EnvShard` (a helper worker's envs, served over
//! a `SharedArrayBuffer`) and `Trainer.shareEnvs` (the trainer's side, `RemoteEnvs`); between
//! training slices the helpers also take a share of an evaluation's episodes (`Trainer.evaluate`).
//!
//! Each helper has a `SharedArrayBuffer` of its own, over which the trainer sends requests and
//! the helper answers them (`link`; the payloads' bytes are `codec`'s). Steps and resets run the
//! same wasm code on the same envs as in one worker, and their bits cross the buffer unchanged,
//! so a run is the same bit for bit on one worker or several (`tests/node/shards.mjs`).

mod codec;
mod link;

use std::cell::RefCell;

use js_sys::SharedArrayBuffer;
use wasm_bindgen::prelude::*;

use super::{js_err, parse_json};
use crate::algo::envs::{rebuild_envs, PoolState, RemoteEnvs};
use crate::algo::policy_file::PolicyData;
use crate::algo::{evaluate, Policy};
use crate::env::{Action, BipedalWalker, EnvConfig, Observation, Step};
use codec::*;
use link::{Link, BUFFER_BYTES, CONTROL_BYTES, OP_EVAL, OP_RESET, OP_STEP, OP_STOP};

/// The bytes of the `SharedArrayBuffer` each helper needs (`Trainer.shareEnvs`).
#[wasm_bindgen(js_name = envShardBufferBytes)]
pub fn env_shard_buffer_bytes() -> u32 {
    BUFFER_BYTES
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
            let (op, body) = link.wait_request()?;
            if op == OP_STOP {
                link.send_reply(Ok(Vec::new()));
                return Ok(());
            }
            link.send_reply(self.work(op, &body));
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
    link.wait_request()?;
    link.send_reply(Err(message.to_string()));
    Ok(())
}

impl EnvShard {
    fn work(&mut self, op: i32, body: &[u8]) -> Result<Vec<u8>, String> {
        match op {
            OP_STEP => {
                let actions = decode_actions(body, self.envs.len())?;
                let steps: Vec<Step> = self
                    .envs
                    .iter_mut()
                    .zip(&actions)
                    .map(|(env, a)| env.step(a).map_err(|e| e.to_string()))
                    .collect::<Result<_, _>>()?;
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
            link(h - 1).send_request(OP_EVAL, &encode_eval(cut(h as u64)..cut(h as u64 + 1), &data))?;
        }
        let mut out = evaluate_here(policy, config, cut(0)..cut(1))?;
        for h in 1..parts as usize {
            out.extend(decode_returns(&link(h - 1).wait_reply(h)?));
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
        let _ = self.each(|_, link| link.send_request(OP_STOP, &[]));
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
            let bytes = encode_actions(&actions[at..at + self.counts[h]]);
            at += self.counts[h];
            link.send_request(OP_STEP, &bytes)
        });
        self.failed = sent.err();
    }

    fn finish_step(&mut self) -> Result<Vec<Step>, String> {
        if let Some(why) = self.failed.take() {
            return Err(why);
        }
        Ok(self.each(|h, link| decode_steps(&link.wait_reply(h + 1)?, self.counts[h]))?.into_iter().flatten().collect())
    }

    fn start_reset(&mut self, seeds: &[Option<u64>]) {
        let mut at = 0;
        let sent = self.each(|h, link| {
            let bytes = encode_seeds(&seeds[at..at + self.counts[h]]);
            at += self.counts[h];
            link.send_request(OP_RESET, &bytes)
        });
        self.failed = sent.err();
    }

    fn finish_reset(&mut self) -> Result<Vec<Option<Observation>>, String> {
        if let Some(why) = self.failed.take() {
            return Err(why);
        }
        Ok(self
            .each(|h, link| decode_resets(&link.wait_reply(h + 1)?, self.counts[h]))?
            .into_iter()
            .flatten()
            .collect())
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
