// A checkpoint written by the native CLI resumes in the page's wasm build (the nodejs package)
// and ends in the same state, bit for bit, as the native run never stopped.
// Usage: node tests/node/checkpoint.mjs <pkg dir> <walker-lab binary>
import { createRequire } from 'node:module';
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import assert from 'node:assert/strict';

const require = createRequire(import.meta.url);
const pkg = require(path.resolve(process.argv[2] ?? 'target/pkg-node', 'walker_lab.js'));
const wl = process.argv[3] ?? 'target/debug/walker-lab';

const tmp = mkdtempSync(path.join(os.tmpdir(), 'walker-lab-checkpoint-'));
// Tuned PPO with 16-step rollouts of 16 envs (the golden run's settings), its learning-rate
// horizon fixed so that both budgets anneal alike. 704 steps stop inside the third rollout.
const train = (steps, out) =>
  execFileSync(wl, [
    'train', '--algo', 'ppo', '--preset', 'tuned',
    '--set', '{"rollout_steps":16,"total_steps":5000000}',
    '--steps', String(steps), '--eval-episodes', '0', '--out', path.join(tmp, out),
  ], { stdio: ['ignore', 'ignore', 'inherit'] });
train(704, 'part');
train(1504, 'whole');

const read = (out, file) => readFileSync(path.join(tmp, out, file), 'utf8');
const t = pkg.Trainer.fromCheckpoint(read('part', 'checkpoint.json'));
assert.equal(t.globalStep, 704);
assert.match(t.checkpointRun, /"walker-lab-cli-run"/, "the CLI's record is kept");
t.train(1504 - 704);
assert.equal(t.globalStep, 1504);

// The whole state (networks, optimisers, normalisers, envs, random stream, counters) as the
// native run left it; only the CLI's own record (and so the checksum) differs.
const core = (text) => {
  const c = JSON.parse(text);
  delete c.run;
  delete c.checksum;
  return JSON.stringify(c);
};
assert.equal(core(t.checkpoint('')), core(read('whole', 'checkpoint.json')), 'wasm resumed = native straight');
assert.equal(t.exportPolicy(), read('whole', 'policy.json'), 'the same policy file');
rmSync(tmp, { recursive: true });
console.log('a CLI checkpoint resumes in wasm to the native bits: ok');
