// Environment throughput of the wasm build under Node: uniform random actions, resets
// included, one thread — the same workload as `walker-lab bench`.
// Usage: node scripts/bench_wasm.mjs [pkg dir] [steps] [--json]
import { createRequire } from 'node:module';
import path from 'node:path';

const args = process.argv.slice(2).filter((a) => a !== '--json');
const json = process.argv.includes('--json');
const require = createRequire(import.meta.url);
const pkg = require(path.resolve(args[0] ?? 'target/pkg-node', 'walker_lab.js'));
const steps = Number(args[1] ?? 200000);

pkg.benchRandomSteps(false, 2000); // warm up the JIT
const t0 = process.hrtime.bigint();
const episodes = pkg.benchRandomSteps(false, steps);
const secs = Number(process.hrtime.bigint() - t0) / 1e9;
const sps = steps / secs;
if (json) {
  console.log(JSON.stringify({ summary: 'bench_wasm', steps, episodes, seconds: secs, steps_per_second: sps, node: process.version }));
} else {
  console.log(`wasm (Node ${process.version}): ${steps} steps, ${episodes} episodes in ${secs.toFixed(2)} s: ${sps.toFixed(0)} steps/s, one thread`);
}
