// Environment throughput of the wasm build under Node: uniform random actions, resets
// included, one thread — the same workload as `walker-lab bench`.
// Usage: node scripts/bench_wasm.mjs [pkg dir] [steps (0: skip the env figure)] [--train [--train-steps=N] [--algo=ALGO]] [--gemm] [--portable-kernel] [--json]
// --portable-kernel: train with the portable matrix product instead of the SIMD128 one the wasm
// build installs (the same bits; to measure what the kernel gives).
import { createRequire } from 'node:module';
import path from 'node:path';

const args = process.argv.slice(2).filter((a) => !a.startsWith('--'));
const json = process.argv.includes('--json');
const require = createRequire(import.meta.url);
const pkg = require(path.resolve(args[0] ?? 'target/pkg-node', 'walker_lab.js'));
const steps = Number(args[1] ?? 200000);

if (process.argv.includes('--portable-kernel') && !pkg.keepPortableKernel()) {
  throw new Error('--portable-kernel: the SIMD128 kernel was already installed');
}
if (!(Number.isInteger(steps) && steps >= 0)) throw new Error(`${args[1]}: give a whole number of env steps (0: no env figure)`);
if (steps > 0) {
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
}

// Whole-loop training throughput of each algorithm × preset inside wasm (same workload as
// `walker-lab bench --only train`; one thread).
if (process.argv.includes('--train')) {
  const stepsArg = process.argv.find((a) => a.startsWith('--train-steps='));
  const trainSteps = stepsArg ? Number(stepsArg.slice('--train-steps='.length)) : 40000;
  if (!(Number.isInteger(trainSteps) && trainSteps > 0)) throw new Error(`${stepsArg}: give a whole number of env steps`);
  const algoArg = process.argv.find((a) => a.startsWith('--algo='));
  const algos = algoArg ? [algoArg.slice('--algo='.length)] : ['q-learning', 'a2c', 'ppo'];
  for (const algo of algos) {
    for (const preset of ['paper', 'tuned']) {
      // Warm up: V8 compiles wasm in tiers, so a loop's first seconds run slower code than the
      // rest. A throwaway run of the same loop first, so that every loop is timed at full speed
      // (as natively) whether or not the env figure above ran before it.
      const warm = new pkg.Trainer(algo, preset, '', false, 1);
      while (warm.globalStep < 5000) warm.trainIteration();
      warm.free?.();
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

// The matrix products of a PPO minibatch (`walker-lab bench --only mlp`'s rows), with the wasm
// build's SIMD128 kernel and with the portable build it replaces, alternately, best of 20 each.
if (process.argv.includes('--gemm')) {
  for (let i = 0; i < pkg.GemmBench.count(); i++) {
    const g = new pkg.GemmBench(i);
    if (!g.sameBits()) throw new Error(`${g.what}: the SIMD128 and portable kernels differ`);
    const reps = Math.max(10, Math.floor(4e6 / g.macs));
    const best = { simd: Infinity, portable: Infinity };
    for (let round = 0; round < 20; round++) {
      for (const kind of ['simd', 'portable']) {
        const t0 = process.hrtime.bigint();
        g.run(reps, kind === 'simd');
        best[kind] = Math.min(best[kind], Number(process.hrtime.bigint() - t0) / 1e9 / reps);
      }
    }
    const gmacs = (s) => g.macs / s / 1e9;
    if (json) {
      console.log(JSON.stringify({ bench: 'wasm_gemm', what: g.what, us: best.simd * 1e6, gmacs: gmacs(best.simd), portable_us: best.portable * 1e6, portable_gmacs: gmacs(best.portable) }));
    } else {
      console.log(`wasm gemm ${g.what.padEnd(34)}: SIMD128 ${(best.simd * 1e6).toFixed(2).padStart(7)} µs, ${gmacs(best.simd).toFixed(1).padStart(5)} GMAC/s; portable ${(best.portable * 1e6).toFixed(2).padStart(7)} µs, ${gmacs(best.portable).toFixed(1).padStart(5)} GMAC/s`);
    }
    g.free();
  }
}
