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
