// A helper worker: a share of one run's envs, stepped for the run's worker (www/worker.js) over
// a SharedArrayBuffer (`EnvShard` and `Trainer.shareEnvs`, src/wasm/shards.rs). It is sent
//   { type: 'shard', env, pool, from, to, buffer }   → replies 'ready' (or 'error'), then serves
// the run's steps and resets, blocked in Atomics.wait between them, until the run stops it
// (a new run, or the worker's end) → replies 'stopped', and waits for the next share. If its
// wasm fails while serving, it answers the run's pending request as failed (envShardFailed), so
// the run stops at once with the reason.
import init, { EnvShard, envShardFailed } from './pkg/walker_lab.js';

const ready = init();

self.onmessage = async (ev) => {
  await ready;
  const m = ev.data;
  if (m.type !== 'shard') return;
  let shard = null;
  let serving = false;
  try {
    shard = new EnvShard(m.env, m.pool, m.from, m.to);
    self.postMessage({ type: 'ready', id: m.id });
    serving = true;
    shard.serve(m.buffer);
    self.postMessage({ type: 'stopped', id: m.id });
  } catch (e) {
    const message = String(e.message ?? e);
    // Failed while serving (a wasm trap): the run's worker is waiting on this helper's reply, so
    // tell it through the buffer (its messages wait until it returns from wasm). If even that
    // fails, its 30 s timeout still stops the run.
    if (serving) try { envShardFailed(m.buffer, `failed: ${message}`); } catch { /* the timeout */ }
    self.postMessage({ type: 'error', id: m.id, message });
  } finally {
    shard?.free();
  }
};
