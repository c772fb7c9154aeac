// A helper worker: a share of one run's envs, stepped for the run's worker (www/worker.js) over
// a SharedArrayBuffer (`EnvShard` and `Trainer.shareEnvs`, src/wasm/shards.rs). It is sent
//   { type: 'shard', env, pool, from, to, buffer }   → replies 'ready' (or 'error'), then serves
// the run's steps and resets, blocked in Atomics.wait between them, until the run stops it
// (a new run, or the worker's end) → replies 'stopped', and waits for the next share.
import init, { EnvShard } from './pkg/walker_lab.js';

const ready = init();

self.onmessage = async (ev) => {
  await ready;
  const m = ev.data;
  if (m.type !== 'shard') return;
  let shard = null;
  try {
    shard = new EnvShard(m.env, m.pool, m.from, m.to);
    self.postMessage({ type: 'ready', id: m.id });
    shard.serve(m.buffer);
    self.postMessage({ type: 'stopped', id: m.id });
  } catch (e) {
    self.postMessage({ type: 'error', id: m.id, message: String(e.message ?? e) });
  } finally {
    shard?.free();
  }
};
