// Training throughput in the browser: for each algorithm × preset, one run for a fixed wall time
// on each worker count of WORKERS (default 1,2: `?workers=N`, the page cross-origin isolated),
// then the page's own env steps/s (steps / seconds inside Trainer.train).
// With --solve SEED [limit-s] [algo]: the tuned preset of algo (a2c by default, or ppo) on seed
// SEED with `?eval=1` (an evaluation on the 100 selection seeds every 204,800 env steps, the CLI's
// `--eval-every 1600` for A2C and `--eval-every 50` for PPO) until the page says solved:
// wall-clock from Start, training and evaluation seconds, env steps, per WORKERS count.
// With --plot instead: the reward chart with 6 runs × 100,000 episodes each — the time to add
// them and the median and worst time of a full redraw, per x mode.
// With --milestones [algo] [limit-s]: one run of the tuned preset (PPO by default) in one worker
// until the mean of its last 100 training episodes passes 0 and then 200 (or the time limit):
// wall time, training time and env steps at each.
// With --first-frame: milliseconds from navigation to the shipped walker's first frame.
// With --fps: the viewer's frame rate while the shipped walker plays, with one PPO run training,
// then one A2C run, and with the study's λ sweep (six runs) training in the page's turns and all at once
// (?parallel=6), with the env steps per second of all runs together beside each.
// Usage (with the page served): node scripts/bench_browser.mjs http://127.0.0.1:8080/ [seconds] [--json] [--plot]
import { WEBGPU_FLAGS, dropProfile, launch, newProfile } from './chromium.mjs';

const argv = process.argv.slice(2).filter((a) => !a.startsWith('--'));
const json = process.argv.includes('--json');
const [url = 'http://127.0.0.1:8080/', seconds = '20'] = argv;
// RENDERER=canvas2d (or webgl2) forces the viewer's renderer: with a software GPU (SwiftShader)
// the viewer's drawing competes with the worker for this machine's two cores.
const renderer = process.env.RENDERER ? `&renderer=${process.env.RENDERER}` : '';
const dir = newProfile('bench');
const ctx = await launch(dir, { flags: WEBGPU_FLAGS });
const page = ctx.pages()[0] ?? (await ctx.newPage());
if (process.argv.includes('--milestones')) {
  const [algo = 'ppo', limit = '1800'] = argv.slice(1);
  await page.goto(`${url}?algo=${algo}&preset=tuned&seed=1&run=1`);
  const t0 = Date.now();
  const marks = [0, 200];
  const found = [];
  while (found.length < marks.length && (Date.now() - t0) / 1000 < Number(limit)) {
    await page.waitForTimeout(1000);
    const r = await page.evaluate(() => {
      const run = window.walkerLab.run;
      const s = run.series;
      return { n: s.avg.length, avg: s.y.length >= 100 ? s.avg[s.avg.length - 1] : null, steps: run.steps, seconds: run.seconds };
    });
    while (found.length < marks.length && r.avg !== null && r.avg > marks[found.length]) {
      const m = { mark: marks[found.length], wallSeconds: (Date.now() - t0) / 1000, trainSeconds: r.seconds, steps: r.steps, episodes: r.n };
      found.push(m);
      if (json) console.log(JSON.stringify({ bench: 'browser_milestone', algo, ...m }));
      else console.log(`browser ${algo} tuned, one worker: mean of 100 episodes > ${m.mark} after ${m.wallSeconds.toFixed(0)} s (${m.trainSeconds.toFixed(0)} s training, ${m.steps.toLocaleString()} env steps, ${m.episodes} episodes)`);
    }
  }
  if (found.length < marks.length) console.log(`browser ${algo} tuned: mean > ${marks[found.length]} not reached within ${limit} s`);
  await ctx.close();
  dropProfile(dir);
  process.exit(0);
}
if (process.argv.includes('--solve')) {
  const [seed = '201', limit = '900', algo = 'a2c'] = argv.slice(1);
  if (!['a2c', 'ppo'].includes(algo)) throw new Error(`--solve: algorithm ${JSON.stringify(algo)}: expected a2c or ppo`);
  for (const w of (process.env.WORKERS ?? '2').split(',')) {
    await page.goto(`${url}?algo=${algo}&preset=tuned&seed=${seed}&eval=1&workers=${w}${renderer}`);
    await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 60000 });
    await page.click('#start');
    const t0 = Date.now();
    let r = null;
    while ((Date.now() - t0) / 1000 < Number(limit)) {
      await page.waitForTimeout(1000);
      r = await page.evaluate(() => window.walkerLab.table[0]);
      if (r?.solvedAt) break;
    }
    const wall = (Date.now() - t0) / 1000;
    const s = r?.solvedAt;
    const out = { bench: 'browser_solve', algo, preset: 'tuned', seed: Number(seed), workers: r?.workers, wallSeconds: s ? wall : null, ...(s ?? {}), last: r?.evaluation };
    if (json) console.log(JSON.stringify(out));
    else if (s) console.log(`browser solve ${algo} tuned seed ${seed}, ${r.workers} worker(s): solved (selection mean ${s.mean.toFixed(1)}) at ${s.steps.toLocaleString()} env steps, ${wall.toFixed(0)} s of wall-clock after Start (${s.trainSeconds.toFixed(1)} s training, ${s.evalSeconds.toFixed(1)} s evaluation)`);
    else console.log(`browser solve ${algo} tuned seed ${seed}, ${r?.workers} worker(s): not solved within ${limit} s (last evaluation ${r?.evaluation?.mean?.toFixed(1) ?? 'none'} at ${r?.steps} env steps)`);
    await page.evaluate(() => document.getElementById('forget').click()); // stopped and deleted: the next page restores no saved run
    await page.waitForFunction(() => window.walkerLab.runs === 0);
  }
  await ctx.close();
  dropProfile(dir);
  process.exit(0);
}
if (process.argv.includes('--first-frame')) {
  // The time from navigation to the shipped walker's first drawn frame, on the GPU path the
  // page picks (WebGPU here, with the flags above), best of three fresh loads.
  const times = [];
  for (let i = 0; i < 3; i++) {
    await page.goto(`${url}?r=${i}${renderer}`);
    await page.waitForFunction(() => document.getElementById('view-status').textContent.startsWith('watching'), null, { timeout: 30000 });
    times.push(await page.evaluate(() => window.walkerLab.firstFrameMs));
  }
  const renderer_ = await page.evaluate(() => window.walkerLab.renderer);
  const ms = Math.min(...times);
  if (json) console.log(JSON.stringify({ bench: 'browser_first_frame', renderer: renderer_, ms, all: times }));
  else console.log(`browser first frame (${renderer_}): ${ms.toFixed(0)} ms after navigation (best of ${times.map((t) => t.toFixed(0)).join(', ')})`);
  await ctx.close();
  dropProfile(dir);
  process.exit(0);
}
if (process.argv.includes('--fps')) {
  // Frames per second and, side by side, the env steps per second of all runs together (wall
  // clock): the page's turns (at most cores − 1 workers train at once) against ?parallel=6 (every
  // worker at once, as before the turns).
  const steps = () => page.evaluate(() => window.walkerLab.table.reduce((a, r) => a + r.steps, 0));
  // A page whose main thread is starved (six runs at once on two cores) may not answer at all:
  // each question gets a minute, and a page that does not answer is measured as unresponsive.
  const ask = (q) => Promise.race([q, new Promise((_, no) => setTimeout(() => no(new Error('unresponsive')), 60000))]);
  const measure = async (what) => {
    try {
      await page.waitForTimeout(5000); // settle
      await ask(page.evaluate(() => window.walkerLab.takeFrameStats()));
      const [t0, s0] = [Date.now(), await ask(steps())];
      await page.waitForTimeout(Number(seconds) * 1000);
      const r = await ask(page.evaluate(() => window.walkerLab.takeFrameStats()));
      const secs = (Date.now() - t0) / 1000;
      const fps = r.count / secs, sps = ((await ask(steps())) - s0) / secs;
      const slots = await ask(page.evaluate(() => window.walkerLab.slots));
      if (json) console.log(JSON.stringify({ bench: 'browser_fps', what, fps, worstGapMs: r.worstGap, envStepsPerSecond: sps, ...slots }));
      else console.log(`browser fps, ${what.padEnd(44)}: ${fps.toFixed(1)} frames/s, longest frame gap ${r.worstGap.toFixed(0)} ms; all runs ${Math.round(sps).toLocaleString()} env steps/s (${slots.training} training at once)`);
      return true;
    } catch (e) {
      if (e.message !== 'unresponsive') throw e;
      if (json) console.log(JSON.stringify({ bench: 'browser_fps', what, fps: 0, unresponsive: true }));
      else console.log(`browser fps, ${what.padEnd(44)}: the page did not answer within a minute`);
      return false;
    }
  };
  // PARALLEL=2,3 adds the sweep with that many training at once.
  const extra = (process.env.PARALLEL ?? '').split(',').filter(Boolean).map((n) => [`?parallel=${n}`, `${n} at once (?parallel=${n})`]);
  for (const [query, how] of [['', 'in turns'], ...extra, ['?parallel=6', 'all at once (?parallel=6)']]) {
    await page.goto(`${url}${query}`);
    await page.waitForFunction(() => document.getElementById('view-status').textContent.startsWith('watching'));
    await page.evaluate(() => window.walkerLab && document.getElementById('forget').click());
    if (!query) await measure('the shipped walker, no training');
    if (!query) {
      await page.click('#start');
      await measure('one PPO run training');
      await page.click('#stop');
      // Tuned A2C: its 128-step iterations bring new episodes to the chart on every frame.
      await page.selectOption('#algo', 'a2c');
      await page.click('#start');
      await measure('one A2C run training');
      await page.evaluate(() => document.getElementById('forget').click()); // stopped and deleted, so the sweep below has its six
      await page.selectOption('#algo', 'ppo');
    }
    await page.click('#sweep');
    // An unresponsive page is left as it is (the browser closes below).
    if (!(await measure(`the λ sweep (6 runs) training, ${how}`))) break;
    await page.click('#stop');
  }
  await ctx.close();
  dropProfile(dir);
  process.exit(0);
}
if (process.argv.includes('--plot')) {
  await page.goto(url);
  const r = await page.evaluate(async () => {
    const { RewardPlot, Series, COLOURS } = await import('./www/plot.js');
    const c = document.createElement('canvas');
    c.width = 560;
    c.height = 300;
    document.body.append(c);
    const plot = new RewardPlot(c);
    const n = 100000;
    const t0 = performance.now();
    for (let k = 0; k < 6; k++) {
      const s = new Series(`run ${k}`, COLOURS[k]);
      const ret = new Float64Array(n), st = new Float64Array(n), it = new Float64Array(n);
      for (let i = 0; i < n; i++) { ret[i] = -100 + (400 * i) / n + 50 * Math.sin(i); st[i] = i * (400 + 50 * k); it[i] = Math.floor(i / 4); }
      s.add(ret, st, it);
      plot.series.push(s);
    }
    const addMs = performance.now() - t0;
    const out = { points: 6 * n, addMs };
    for (const mode of ['steps', 'episodes', 'iterations']) {
      const times = [];
      plot.dirty = true;
      plot.draw(mode); // warm-up: the first draw of a mode compiles its code paths
      for (let r = 0; r < 30; r++) { plot.dirty = true; const t = performance.now(); plot.draw(mode); times.push(performance.now() - t); }
      times.sort((a, b) => a - b);
      out[mode] = { median: times[15], max: times[29] };
    }
    return out;
  });
  if (json) console.log(JSON.stringify({ bench: 'browser_plot', ...r }));
  else {
    console.log(`browser plot: ${r.points.toLocaleString()} episodes in 6 runs added in ${r.addMs.toFixed(0)} ms`);
    for (const m of ['steps', 'episodes', 'iterations']) console.log(`  redraw, x = ${m.padEnd(10)}: median ${r[m].median.toFixed(1)} ms, worst ${r[m].max.toFixed(1)} ms (30 redraws after a warm-up)`);
  }
  await ctx.close();
  dropProfile(dir);
  process.exit(0);
}
const ALGOS = (process.env.ALGOS ?? 'q-learning,a2c,ppo').split(',');
for (const algo of ALGOS) {
  for (const preset of ['paper', 'tuned']) {
    for (const w of (process.env.WORKERS ?? '1,2').split(',')) {
      await page.goto(`${url}?algo=${algo}&preset=${preset}&seed=1&workers=${w}${renderer}`);
      await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 60000 });
      await page.click('#start');
      await page.waitForTimeout(Number(seconds) * 1000);
      const r = await page.evaluate(() => ({ steps: window.walkerLab.run.steps, seconds: window.walkerLab.run.seconds, sps: window.walkerLab.run.sps, workers: window.walkerLab.table[0].workers }));
      if (json) console.log(JSON.stringify({ bench: 'browser_train', algo, preset, ...r }));
      else console.log(`browser train ${algo.padEnd(10)} ${preset.padEnd(5)}: ${r.steps} env steps in ${r.seconds.toFixed(1)} s of training: ${Math.round(r.sps)} env steps/s (${r.workers} worker${r.workers > 1 ? 's' : ''})`);
      // Forget it (stopped and deleted), so that the next page restores no saved run.
      await page.evaluate(() => document.getElementById('forget').click());
      await page.waitForFunction(() => window.walkerLab.runs === 0);
    }
  }
}
await ctx.close();
dropProfile(dir);
