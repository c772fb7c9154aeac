// Environment throughput of the wasm build under Node: uniform random actions, resets
// included, one thread — the same workload as `walker-lab bench`.
// Usage: node scripts/bench_wasm.mjs [pkg dir] [steps] [--train] [--json]
import { createRequire } from 'node:module';
import path from 'node:path';

const args = process.argv.slice(2).filter((a) => !a.startsWith('--'));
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

// Whole-loop training throughput of each algorithm × preset inside wasm (same workload as
// `walker-lab bench --only train`; one thread).
if (process.argv.includes('--train')) {
  const trainSteps = 40000;
  for (const algo of ['q-learning', 'a2c', 'ppo']) {
    for (const preset of ['paper', 'tuned']) {
      const t = new pkg.Trainer(algo, preset, '', false, 1);
      const t0 = process.hrtime.bigint();
      // Whole iterations, each to the end of its update, as in `walker-lab bench`.
      while (t.globalStep < trainSteps || t.iteration === 0) t.trainIteration();
      const s = Number(process.hrtime.bigint() - t0) / 1e9;
      const sps = t.globalStep / s;
      if (json) {
        console.log(JSON.stringify({ bench: 'wasm_train', algo, preset, env_steps: t.globalStep, seconds: s, env_steps_per_second: sps }));
      } else {
        console.log(`wasm train ${algo.padEnd(10)} ${preset.padEnd(5)}: ${t.globalStep} env steps in ${s.toFixed(2)} s: ${sps.toFixed(0)} env steps/s`);
      }
    }
  }
}
