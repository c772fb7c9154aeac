// Drives the nodejs build of WalkerEnv from plain JavaScript: reset, step, a refused NaN
// action, and the re-tuned heuristic walking. Usage: node tests/node/smoke.mjs <pkg dir>
import { createRequire } from 'node:module';
import path from 'node:path';
import assert from 'node:assert/strict';

const require = createRequire(import.meta.url);
const pkg = require(path.resolve(process.argv[2] ?? 'target/pkg-node', 'walker_lab.js'));

const env = new pkg.WalkerEnv(false);
const obs = env.reset(0);
assert.ok(obs instanceof Float32Array && obs.length === 24, 'reset gives 24 floats');
const step = env.step(new Float32Array([0.5, -0.5, 0.5, -0.5]));
assert.equal(step.obs.length, 24);
assert.equal(typeof step.reward, 'number');
assert.equal(step.terminated, false);
assert.equal(step.truncated, false);
assert.throws(() => env.step(new Float32Array([NaN, 0, 0, 0])), /action\[0\] is NaN/);
assert.throws(() => env.step(new Float32Array([0, 0, 0])), /4 numbers/);
assert.throws(() => env.reset(-1), /seed/);

const controller = new pkg.HeuristicController(true);
let o = env.reset(7);
let ret = 0;
for (;;) {
  const s = env.step(controller.act(o));
  ret += s.reward;
  o = s.obs;
  if (s.terminated || s.truncated) break;
}
assert.ok(env.hullX > 80, `the tuned heuristic walks (hull x ${env.hullX})`);
console.log(`node smoke test ok: tuned heuristic seed 7 return ${ret.toFixed(1)}, ${env.steps} steps`);

// The training API from JavaScript: messages name the field; the checksum of a short run
// equals the native build's (the golden values live in tests/common/golden.rs).
import fs from 'node:fs';
const golden = fs.readFileSync(path.resolve(path.dirname(new URL(import.meta.url).pathname), '../common/golden.rs'), 'utf8');
const training = golden.match(/GOLDEN_TRAINING: \[u64; 3\] = \[([^\]]+)\]/)[1].split(',').map((s) => s.trim().replace(/^0x/, '').replaceAll('_', ''));
for (let i = 0; i < 3; i++) assert.equal(pkg.trainingChecksum(i), training[i], `training checksum ${i} equals the native one`);

assert.throws(() => new pkg.Trainer('ppo', 'tuned', '{"lambda": 1.5}', false, 1), /lambda must be in \[0, 1\], got 1.5/);
assert.throws(() => new pkg.Trainer('ppo', 'tuned', '{"lambda": "x"}', false, 1), /lambda/);
const trainer = new pkg.Trainer('a2c', 'tuned', '', false, 1);
let ended = 0;
for (let i = 0; i < 20; i++) ended += trainer.train(512);
const returns = trainer.episodeReturns();
assert.ok(returns instanceof Float64Array);
assert.ok(ended > 0 && trainer.globalStep >= 10240, `trained ${trainer.globalStep} steps, ${ended} episodes`);
trainer.setConfig('{"lambda": 0.5}');
assert.throws(() => trainer.setConfig('{"gamma": 2}'), /gamma/);
assert.ok(JSON.parse(trainer.configJson()).lambda === 0.5);
const viewer = new pkg.Viewer(false, 0);
assert.equal(viewer.loadPolicy(trainer.exportPolicy()), 'a2c');
for (let i = 0; i < 10; i++) viewer.step(new Float32Array(0));
assert.equal(viewer.steps, 10);
console.log(`node training API ok: a2c tuned ${trainer.globalStep} steps, ${ended} episodes; checksums equal native`);
