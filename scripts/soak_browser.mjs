// A long sitting: the study's λ sweep (six tuned PPO runs, one worker each) trains in headless
// Chromium for MINUTES (default 30), while the page's JS heap and wasm memory and each worker's
// wasm memory (and JS heap, where the browser reports it) are sampled every minute (every
// MINUTES × 6 seconds for runs shorter than 10 minutes), the page's heap after a full garbage
// collection (Chromium reports no JS heap inside a worker). Memory must stay flat: after a warm-up
// (the first 5 minutes, or the first third of a shorter run), no figure may grow by more than
// 10% of its value at the end of the warm-up. Runs are saved in IndexedDB as usual, so this
// also soaks the saving. Not part of CI, which runs `--minutes 2`: no crash, no page error, and
// flat wasm memory (the page heap is reported; a leak shows only over the long run).
// Usage (with the page served): node scripts/soak_browser.mjs http://127.0.0.1:8080/ [--minutes 30] [--json]
import { dropProfile, launch, newProfile } from './chromium.mjs';
import assert from 'node:assert/strict';

const argv = process.argv.slice(2);
const flag = (name, fallback) => {
  const i = argv.indexOf(name);
  return i >= 0 ? argv[i + 1] : fallback;
};
const url = argv.find((a) => /^https?:/.test(a)) ?? 'http://127.0.0.1:8080/';
const minutes = Number(flag('--minutes', '30'));
assert.ok(Number.isFinite(minutes) && minutes > 0, `--minutes must be a positive number, got ${flag('--minutes')}`);
const json = argv.includes('--json');
const every = minutes >= 10 ? 60 : minutes * 6; // seconds between samples
const warmup = Math.min(5, minutes / 3) * 60; // seconds
const LIMIT = 0.1;

const dir = newProfile('soak');
const ctx = await launch(dir, { flags: ['--enable-precise-memory-info', '--js-flags=--expose-gc'] });
const page = ctx.pages()[0] ?? (await ctx.newPage());
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
const MB = (b) => (b === null || b === undefined ? 'n/a' : `${(b / 2 ** 20).toFixed(1)} MB`);

/** One sample: the named figures in bytes (null where the browser does not say). */
async function sample() {
  // A full garbage collection first, so the page's heap is what it keeps (the checkpoints it
  // saves every few seconds are megabytes of garbage until collected).
  const m = await page.evaluate(() => { window.gc?.(); return window.walkerLab.memory(); });
  const s = { 'page heap': m.page.heap, 'page wasm': m.page.wasm };
  m.workers.forEach((w, i) => {
    s[`worker ${i + 1} wasm`] = w?.wasm ?? null;
    s[`worker ${i + 1} heap`] = w?.heap ?? null;
  });
  s.steps = await page.evaluate(() => window.walkerLab.table.reduce((a, r) => a + r.steps, 0));
  return s;
}

try {
  // parallel=6: all six train at once, the load this soak is about. In the page's turns (one
  // at a time on two cores) each run would reach in a 2-minute run a sixth of the training the
  // warm-up assumes, and a worker's wasm memory still climbs to its high-water mark after it.
  await page.goto(`${url}?algo=ppo&preset=tuned&renderer=canvas2d&parallel=6`);
  await page.waitForFunction(() => window.walkerLab?.renderer, null, { timeout: 60000 });
  await page.click('#sweep');
  await page.waitForFunction(() => window.walkerLab.runs === 6 && window.walkerLab.table.every((r) => r.steps > 0), null, { timeout: 120000 });
  const t0 = Date.now();
  const samples = [];
  for (let t = every; t <= minutes * 60 + 1e-9; t += every) {
    await page.waitForTimeout(Math.max(0, t0 + t * 1000 - Date.now()));
    const s = { t, ...(await sample()) };
    samples.push(s);
    const crashed = await page.evaluate(() => window.walkerLab.table.filter((r) => r.crashed).map((r) => r.crashed));
    assert.deepEqual(crashed, [], 'no run crashed');
    if (json) console.log(JSON.stringify({ soak: 'sample', ...s }));
    else {
      const workers = Object.keys(s).filter((k) => k.endsWith('wasm') && k.startsWith('worker')).map((k) => s[k]);
      console.log(`${(t / 60).toFixed(1)} min: ${s.steps.toLocaleString()} env steps in all; page heap ${MB(s['page heap'])}, page wasm ${MB(s['page wasm'])}, workers' wasm ${MB(Math.min(...workers))}–${MB(Math.max(...workers))}`);
    }
  }
  // Growth after the warm-up, per figure.
  const base = samples.filter((s) => s.t >= warmup)[0] ?? samples[0];
  const last = samples[samples.length - 1];
  // The six runs have the same networks and envs, so the wasm memory one worker had reached by
  // the warm-up's end is a plateau the others reach as they get their turns: a worker's growth is
  // counted from the larger of its own and that (a worker that had fewer turns is not leaking).
  const isWorker = (k) => k.startsWith('worker') && k.endsWith('wasm');
  const plateau = Math.max(0, ...Object.keys(base).filter((k) => isWorker(k) && base[k] !== null).map((k) => base[k]));
  const growth = Object.keys(base)
    .filter((k) => k !== 't' && k !== 'steps' && base[k] !== null && last[k] !== null)
    .map((k) => {
      const from = isWorker(k) ? Math.max(base[k], plateau) : base[k];
      return { figure: k, from, to: last[k], growth: (last[k] - from) / from };
    });
  const worst = growth.reduce((a, g) => (g.growth > a.growth ? g : a), { growth: -Infinity });
  if (json) console.log(JSON.stringify({ soak: 'summary', minutes, warmupSeconds: warmup, growth, worst, errors }));
  else {
    for (const g of growth) console.log(`  ${g.figure}: ${MB(g.from)} at ${(base.t / 60).toFixed(1)} min → ${MB(g.to)} at ${(last.t / 60).toFixed(1)} min (${(100 * g.growth).toFixed(1)}%)`);
    const scope = minutes >= 10 ? '' : ' for the wasm memory (the page heap is reported only, in a run under 10 minutes)';
    console.log(`soak: ${minutes} min, six runs; largest growth after the warm-up ${(100 * worst.growth).toFixed(1)}% (${worst.figure}), limit ${100 * LIMIT}%${scope}`);
  }
  assert.deepEqual(errors, [], 'no page errors');
  // A run shorter than 10 minutes (CI's) is still in the stretch where the page's heap grows
  // with the many short episodes it keeps for the chart and the CSV, and one sample after a GC
  // varies by ±1.5 MB: there the heap is reported, and only the wasm memory held to the limit.
  const held = minutes >= 10 ? growth : growth.filter((g) => g.figure.endsWith('wasm'));
  for (const g of held) assert.ok(g.growth < LIMIT, `${g.figure} grew ${(100 * g.growth).toFixed(1)}% after the warm-up`);
} finally {
  await ctx.close();
  dropProfile(dir);
}
