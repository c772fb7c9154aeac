// A run whose envs are shared across workers (Trainer.shareEnvs, helpers serving EnvShard over
// SharedArrayBuffers, as the page's www/shard.js does) gives the same bits as on one worker:
// from the start, after a resume from a checkpoint, for A2C and PPO. An evaluation shared with
// the helpers gives the returns of one on a single worker, and those of the native CLI's
// `wl eval` for the same policy. Bad shares are refused.
// Usage: node tests/node/shards.mjs <pkg dir> [walker-lab binary]
import { createRequire } from 'node:module';
import { Worker } from 'node:worker_threads';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import assert from 'node:assert/strict';

const require = createRequire(import.meta.url);
const dir = path.resolve(process.argv[2] ?? 'target/pkg-node');
const pkg = require(path.join(dir, 'walker_lab.js'));
const wl = process.argv[3] ?? 'target/debug/walker-lab';

// A helper thread: takes one share, serves it until stopped, then takes the next.
const HELPER = `
const { parentPort, workerData } = require('node:worker_threads');
const pkg = require(workerData);
parentPort.on('message', (m) => {
  let shard;
  try {
    shard = new pkg.EnvShard(m.env, m.pool, m.from, m.to);
    parentPort.postMessage({ type: 'ready' });
    shard.serve(m.buffer);
    parentPort.postMessage({ type: 'stopped' });
  } catch (e) {
    parentPort.postMessage({ type: 'error', message: String(e.message ?? e) });
  } finally {
    shard?.free();
  }
});`;
const helpers = [];
const helper = (h) => {
  while (helpers.length <= h) helpers.push(new Worker(HELPER, { eval: true, workerData: path.join(dir, 'walker_lab.js') }));
  return helpers[h];
};

/** Shares `t`'s envs over `workers` workers (as www/worker.js does); resolves when the helpers serve. */
async function share(t, workers) {
  const shares = Array.from(t.envShares(workers));
  const env = t.envConfigJson();
  const pool = t.envPoolJson();
  const buffers = shares.slice(1).map(() => new SharedArrayBuffer(pkg.envShardBufferBytes()));
  let from = shares[0];
  await Promise.all(shares.slice(1).map((n, h) => new Promise((resolve, reject) => {
    const w = helper(h);
    w.removeAllListeners('message');
    w.on('message', (m) => (m.type === 'ready' ? resolve() : m.type === 'error' ? reject(new Error(m.message)) : null));
    w.postMessage({ env, pool, from, to: from + n, buffer: buffers[h] });
    from += n;
  })));
  t.shareEnvs(buffers, Uint32Array.from(shares));
  return shares;
}

const core = (t) => {
  const c = JSON.parse(t.checkpoint(''));
  delete c.checksum;
  return JSON.stringify(c);
};

const cases = [
  { algo: 'a2c', preset: 'tuned', overrides: {}, steps: 16 * 8 * 40, seed: 5 },
  { algo: 'ppo', preset: 'tuned', overrides: { rollout_steps: 16, total_steps: 5000000 }, steps: 16 * 16 * 3, seed: 6 },
];
for (const c of cases) {
  const make = () => new pkg.Trainer(c.algo, c.preset, JSON.stringify(c.overrides), false, c.seed);
  const one = make();
  let t0 = performance.now();
  one.train(c.steps);
  const oneMs = performance.now() - t0;

  const shared = make();
  const shares = await share(shared, 3);
  assert.deepEqual(shares, [6, 5, 5], 'sixteen envs over three workers');
  assert.equal(shared.localEnvs, 6);
  t0 = performance.now();
  shared.train(c.steps);
  const sharedMs = performance.now() - t0;
  assert.equal(shared.globalStep, one.globalStep);
  assert.equal(core(shared), core(one), `${c.algo}: three workers give the bits of one`);
  // Five episodes over three workers (blocks of 1, 2 and 2): the returns of one worker, in seed
  // order, and of the native evaluation of the same policy file.
  const first = pkg.selectionSeeds();
  const [e1, e3] = [one.evaluate(first, 5), shared.evaluate(first, 5)];
  assert.equal(e1.returns.length, 5);
  assert.deepEqual(Array.from(e3.returns), Array.from(e1.returns), `${c.algo}: an evaluation shared by three workers`);
  assert.equal(e3.solved, false);
  if (c.algo === 'a2c') {
    // Stopping early (the page's *Check for solved*): three workers stop after the same block as
    // one, with the first returns of the evaluation that plays all 100.
    const all = one.evaluate(first, 100);
    assert.equal(all.stoppedEarly, false);
    assert.equal(all.stoppedBy, null);
    // Under each rule (`wl train --eval-stop`'s): the same first returns, and the rule that
    // stopped it named; the likely rule gives up no later than the bound.
    const played = {};
    for (const rule of ['bound', 'likely']) {
      const cut = shared.evaluate(first, 100, rule);
      assert.ok(cut.stoppedEarly && cut.returns.length % 10 === 0 && cut.returns.length < 100, `${rule}: stopped after ${cut.returns.length}`);
      assert.ok(['bound', 'likely'].includes(cut.stoppedBy) && (rule === 'likely' || cut.stoppedBy === 'bound'), `${rule}: stopped by ${cut.stoppedBy}`);
      assert.equal(typeof cut.reason, 'string');
      assert.deepEqual(Array.from(cut.returns), Array.from(all.returns).slice(0, cut.returns.length), `${rule}: the first returns of the whole evaluation`);
      assert.deepEqual(Array.from(one.evaluate(first, 100, rule).returns), Array.from(cut.returns), `${rule}: one worker stops where three do`);
      played[rule] = cut.returns.length;
    }
    assert.ok(played.likely <= played.bound, `likely ${played.likely} episodes, bound ${played.bound}`);
    assert.throws(() => one.evaluate(first, 100, 'maybe'), /eval stop must be one of bound, likely, got "maybe"/);
  }
  const tmp = mkdtempSync(path.join(os.tmpdir(), 'walker-lab-shards-'));
  try {
    writeFileSync(path.join(tmp, 'policy.json'), shared.exportPolicy());
    const lines = execFileSync(wl, ['eval', '--policy', path.join(tmp, 'policy.json'), '--episodes', '5',
      '--first-seed', String(first), '--json'], { encoding: 'utf8' }).trim().split('\n').map((l) => JSON.parse(l));
    const returns = lines.filter((l) => l.seed !== undefined).map((l) => l.return);
    assert.deepEqual(returns, Array.from(e3.returns), `${c.algo}: the native CLI's returns for the same policy`);
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
  shared.free(); // stops its helpers' serving, so they can take the next run's shares

  // Half-way, a checkpoint; resumed on two workers, it ends where the run on one worker ends.
  const half = make();
  half.train(c.steps / 2);
  const resumed = pkg.Trainer.fromCheckpoint(half.checkpoint(''));
  half.free();
  assert.deepEqual(await share(resumed, 2), [8, 8]);
  resumed.train(one.globalStep - resumed.globalStep);
  assert.equal(core(resumed), core(one), `${c.algo}: resumed on two workers, the same bits`);
  console.log(`${c.algo} ${c.preset}: ${one.globalStep} env steps, the same checkpoint on 1, 3 and (resumed) 2 workers; ${oneMs.toFixed(0)} ms on one, ${sharedMs.toFixed(0)} ms on three (this machine, not a benchmark)`);
  one.free();
  resumed.free();
}

// Refusals name what is wrong, and change nothing.
const t = new pkg.Trainer('a2c', 'tuned', '{}', false, 1);
assert.throws(() => t.shareEnvs([new SharedArrayBuffer(pkg.envShardBufferBytes())], Uint32Array.from([8, 7])), /must add up/);
assert.throws(() => t.shareEnvs([new SharedArrayBuffer(64)], Uint32Array.from([8, 8])), new RegExp(`must be ${pkg.envShardBufferBytes()} bytes, got 64`));
assert.throws(() => t.shareEnvs([new ArrayBuffer(8)], Uint32Array.from([8, 8])), /must be a SharedArrayBuffer/);
assert.throws(() => t.shareEnvs([], Uint32Array.from([8, 8])), /2 shares for this worker and 0 helpers/);
assert.equal(t.localEnvs, 16);
assert.throws(() => new pkg.EnvShard(t.envConfigJson(), t.envPoolJson(), 10, 20), /envs 10\.\.20 of a pool of 16: out of range/);
assert.throws(() => new pkg.EnvShard('{', t.envPoolJson(), 0, 1), /env config: not JSON/);
t.train(256);
assert.equal(t.globalStep, 256, 'a run whose sharing was refused trains on one worker');
const q = new pkg.Trainer('q-learning', 'paper', '{}', false, 1);
assert.deepEqual(Array.from(q.envShares(4)), [1], "Q-learning's single env stays on one worker");

// A helper that fails while serving answers the pending request as failed (www/shard.js does so
// when its wasm traps): the run stops at once with the reason, not after the 30 s timeout.
const FAILING = `
const { parentPort, workerData } = require('node:worker_threads');
const pkg = require(workerData);
parentPort.on('message', (m) => {
  parentPort.postMessage({ type: 'ready' });
  pkg.envShardFailed(m.buffer, 'failed: a simulated trap');
});`;
{
  const f = new pkg.Trainer('a2c', 'tuned', '{}', false, 2);
  const shares = Array.from(f.envShares(2));
  const buffer = new SharedArrayBuffer(pkg.envShardBufferBytes());
  const failing = new Worker(FAILING, { eval: true, workerData: path.join(dir, 'walker_lab.js') });
  await new Promise((resolve) => { failing.once('message', resolve); failing.postMessage({ buffer }); });
  f.shareEnvs([buffer], Uint32Array.from(shares));
  const t0 = performance.now();
  assert.throws(() => f.train(256), /env worker 1: failed: a simulated trap/);
  const ms = performance.now() - t0;
  assert.ok(ms < 10000, `the run stopped after ${ms.toFixed(0)} ms, not at its 30 s timeout`);
  f.free();
  await failing.terminate();
  console.log(`a helper failing while serving stops the run with its reason after ${ms.toFixed(0)} ms`);
}

for (const w of helpers) await w.terminate();
console.log('shards: ok');
