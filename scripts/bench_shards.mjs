// A run's envs shared across worker threads in Node (the page's helper workers without the page:
// no drawing competes for the cores), against one worker: tuned A2C's or PPO's training env
// steps/s after a warm-up, and a 20-episode evaluation, alternating 1 and 2 workers twice.
// Usage: node scripts/bench_shards.mjs [a2c|ppo] [env steps] [pkg dir]   (pkg: target/pkg-node)
import { createRequire } from 'node:module';
import { Worker } from 'node:worker_threads';
import path from 'node:path';
const require = createRequire(import.meta.url);
const p = path.resolve(process.argv[4] ?? 'target/pkg-node', 'walker_lab.js');
const pkg = require(p);
const HELPER = `const { parentPort, workerData } = require('node:worker_threads'); const pkg = require(workerData);
parentPort.on('message', (m) => { let s = new pkg.EnvShard(m.env, m.pool, m.from, m.to); parentPort.postMessage({type:'ready'}); s.serve(m.buffer); s.free(); parentPort.postMessage({type:'stopped'}); });`;
const helpers = [];
async function share(t, workers) {
  const shares = Array.from(t.envShares(workers));
  while (helpers.length < shares.length - 1) helpers.push(new Worker(HELPER, { eval: true, workerData: p }));
  const bufs = shares.slice(1).map(() => new SharedArrayBuffer(pkg.envShardBufferBytes()));
  let from = shares[0];
  await Promise.all(shares.slice(1).map((n, h) => new Promise((res) => { const w = helpers[h]; w.removeAllListeners('message'); w.on('message', (m) => m.type === 'ready' && res()); w.postMessage({ env: t.envConfigJson(), pool: t.envPoolJson(), from, to: from + n, buffer: bufs[h] }); from += n; })));
  t.shareEnvs(bufs, Uint32Array.from(shares));
}
const [algo, steps] = [process.argv[2] ?? 'a2c', Number(process.argv[3] ?? 100000)];
for (const w of [1, 2, 1, 2]) {
  const t = new pkg.Trainer(algo, 'tuned', '{}', false, 1);
  if (w > 1) await share(t, w);
  t.train(20000); // warm-up
  const t0 = performance.now();
  t.train(steps);
  const s = (performance.now() - t0) / 1000;
  const e0 = performance.now(); const ev = t.evaluate(1000000, 20); const es = (performance.now() - e0) / 1000;
  console.log(`${algo} tuned, ${w} worker(s): ${Math.round(steps / s)} env steps/s; 20-episode evaluation ${es.toFixed(2)} s (mean ${ev.mean.toFixed(1)})`);
  t.free();
}
for (const h of helpers) await h.terminate();
