// The page as a lesson (issue 15), in headless Chromium: the guided tour on a first visit
// (steps, dismissed and remembered, reopened by "?"); knob help on hover and focus, in the Rust
// tables' words; the new-seed button (a fresh seed, kept in the URL); the λ lens (it changes
// when λ is dragged, and again when the run learns); the run's ghost curve from the study's
// data and the findings panel with the run on it; a click on a run's row puts that run's walker
// in the viewer, its hull in the run's colour; and with the study's λ sweep (paper preset) every
// run has its ghost, at most `slots` train at once and every run keeps progressing.
// Every check runs and the failures are listed at the end.
// Usage: node tests/browser/lesson.mjs http://127.0.0.1:PORT/
import { dropProfile, launch, newProfile } from '../../scripts/chromium.mjs';
import { checks } from './checks.mjs';

const url = process.argv[2] ?? 'http://127.0.0.1:8080/';
const dir = newProfile('lesson');
const ctx = await launch(dir, { tour: true, viewport: { width: 1280, height: 900 } });
const page = ctx.pages()[0] ?? (await ctx.newPage());
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
const { check, fail, finish } = checks('lesson');
const lab = (fn, arg) => page.evaluate(fn, arg);
const ready = () => page.waitForFunction(() => window.walkerLab && document.getElementById('view-status').textContent.startsWith('watching'), null, { timeout: 60000 });
/** How many pixels of `canvasId` are within 12 of the CSS colour `hex`. */
const colourPixels = (canvasId, hex) => lab(([id, h]) => {
  const c = document.getElementById(id);
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  const [r, g, b] = [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
  let n = 0;
  for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - r) < 12 && Math.abs(d[i + 1] - g) < 12 && Math.abs(d[i + 2] - b) < 12) n++;
  return n;
}, [canvasId, hex]);

try {
  await page.goto(url);
  await ready();

  await check('the tour opens on a first visit, steps through, is remembered, and "?" reopens it', async () => {
    if ((await lab(() => walkerLab.tour)) !== 0) fail(`the tour is at ${await lab(() => walkerLab.tour)} on a first visit, not step 0`);
    const lit = [];
    for (let i = 0; i < 5; i++) {
      lit.push(await lab(() => document.querySelector('.tour-lit')?.id ?? null));
      await page.click('#tour [data-tour=next]');
    }
    if (lit.join() !== 'view,start,sweep,lens-box,study-box') fail(`it outlined ${lit.join(', ')}`);
    if ((await lab(() => walkerLab.tour)) !== null) fail('Done did not close it');
    await page.reload();
    await ready();
    if ((await lab(() => walkerLab.tour)) !== null) fail('it opened again after a reload');
    await page.click('#tour-open');
    if ((await lab(() => walkerLab.tour)) !== 0) fail('"?" did not open it');
    await page.keyboard.press('Escape');
    if ((await lab(() => walkerLab.tour)) !== null) fail('Escape did not close it');
    return 'five steps: the walker, Start, the λ sweep, the λ lens, the study';
  });

  await check('every knob explains itself on hover and focus, in the knob tables\' words', async () => {
    await page.hover('#lambda');
    const help = page.locator('[data-knob=lambda] .help');
    if (!(await help.isVisible())) fail('no help shown on hovering λ');
    const text = await help.textContent();
    for (const want of ['GAE λ', 'The study tried 0.5, 0.7, 0.9, 0.95, 0.97, 0.99', 'Raise it: ']) if (!text.includes(want)) fail(`λ's help lacks "${want}": ${text}`);
    await page.mouse.move(900, 880);
    await page.focus('#gamma');
    if (!(await page.locator('[data-knob=gamma] .help').isVisible())) fail('no help shown while γ has focus');
    return text.slice(0, 70) + '…';
  });

  await check('new seed draws a fresh seed from the OS, shows it and keeps it in the URL', async () => {
    const seeds = [];
    for (let i = 0; i < 2; i++) {
      await page.click('#new-seed');
      const v = await page.inputValue('#seed');
      const n = Number(v);
      if (!Number.isSafeInteger(n) || n < 0) fail(`the seed field says "${v}"`);
      if (new URL(page.url()).searchParams.get('seed') !== v) fail(`the URL has seed=${new URL(page.url()).searchParams.get('seed')}, the field ${v}`);
      seeds.push(v);
    }
    if (seeds[0] === seeds[1]) fail(`two draws gave the same seed ${seeds[0]}`);
    await page.fill('#seed', '1');
    return seeds.join(', then ');
  });

  // One tuned PPO run at the preset's λ, which the study's data has (the report's PPO tuned runs).
  await page.click('#start');
  await page.waitForFunction(() => window.walkerLab.lens.iteration !== null, null, { timeout: 120000 });

  await check('the λ lens changes when λ is dragged', async () => {
    const before = await lab(() => walkerLab.lens.pixels());
    const from = await page.inputValue('#lens-lambda');
    await page.locator('#lens-lambda').fill('0.2');
    const after = await lab(() => walkerLab.lens.pixels());
    if ((await lab(() => walkerLab.lens.lambda)) !== 0.2) fail(`the slider is at ${await lab(() => walkerLab.lens.lambda)}`);
    if (before[0] === after[0]) fail('the time plot did not change');
    if (before[1] === after[1]) fail('the plot over λ did not change (its λ marker)');
    const label = await page.textContent('#lens-value');
    if (label !== '0.20') fail(`the slider's value says ${label}`);
    return `iteration ${await lab(() => walkerLab.lens.iteration) + 1}'s rollout, λ ${from} → 0.2`;
  });

  await check('the λ lens changes when the run learns', async () => {
    const [it, pixels] = await lab(() => [walkerLab.lens.iteration, walkerLab.lens.pixels()]);
    await page.waitForFunction((i) => walkerLab.lens.iteration > i, it, { timeout: 120000 });
    const [it2, pixels2] = await lab(() => [walkerLab.lens.iteration, walkerLab.lens.pixels()]);
    if (pixels2[0] === pixels[0] || pixels2[1] === pixels[1]) fail(`iteration ${it2 + 1}'s rollout draws the same as iteration ${it + 1}'s`);
    if (!(await page.textContent('#lens-status')).includes(`iteration ${it2 + 1}`)) fail('the status line does not name the new iteration');
    return `iteration ${it + 1} → ${it2 + 1}`;
  });

  await check("the run's ghost: the study's curve for its algorithm, preset and λ, in the legend", async () => {
    await page.waitForFunction(() => walkerLab.ghosts.length === 1, null, { timeout: 10000 });
    const g = await lab(() => walkerLab.ghosts);
    if (!g[0].run.startsWith('ppo (tuned)') || g[0].points < 100) fail(JSON.stringify(g));
    const legend = await lab(() => walkerLab.plotLayout.legend.map((l) => l.label));
    if (!legend.some((l) => l.includes("the study's mean"))) fail(`legend: ${legend.join(' | ')}`);
    return `${g[0].points} points behind ${g[0].run}`;
  });

  await check('the findings panel shows the study and the run on it', async () => {
    await page.waitForFunction(() => window.walkerLab.points > 0, null, { timeout: 120000 });
    await page.waitForTimeout(1500); // the panel redraws once a second
    const ink = await colourPixels('findings', '#333333');
    const run = await colourPixels('findings', '#1f77b4');
    if (ink < 200) fail(`${ink} dark pixels: the study's points are not drawn`);
    if (run < 15) fail(`${run} pixels in the run's colour: the run is not marked`);
    const caption = await page.textContent('#findings-caption');
    if (!caption.includes('95% interval')) fail(caption);
    return `${ink} pixels of the study's points, ${run} of the run's marker`;
  });

  await check("a click on a run's row watches that run's walker, in its colour", async () => {
    await page.waitForFunction(() => window.walkerLab.run?.policy, null, { timeout: 60000 });
    await page.locator('#stats tbody tr[data-i="0"] td').first().click();
    await page.waitForTimeout(300);
    if ((await page.inputValue('#watch')) !== 'run') fail(`Watch is "${await page.inputValue('#watch')}"`);
    const status = await page.textContent('#view-status');
    if (!status.startsWith('watching ppo (tuned)')) fail(status);
    const hull = await lab(() => {
      const p = walkerLab.scene();
      const want = [0x1f, 0x77, 0xb4].map((v) => v / 255);
      let i = 4, found = false;
      while (i < p.length) {
        const kind = p[i], n = p[i + 1];
        if (kind === 0 && want.every((v, k) => Math.abs(p[i + 2 + k] - v) < 1e-3)) found = true;
        i += 6 + 2 * n;
      }
      return found;
    });
    if (!hull) fail("no polygon of the scene has the run's colour");
    await page.selectOption('#watch', 'pretrained');
    return status;
  });

  await check("the study's λ sweep: a ghost per run, runs take turns, and every run progresses", async () => {
    await page.selectOption('#preset', 'paper');
    await page.click('#sweep');
    await page.waitForFunction(() => walkerLab.runs === 6 && walkerLab.ghosts.length === 6, null, { timeout: 20000 });
    const { slots, training } = await lab(() => walkerLab.slots);
    const cores = await lab(() => navigator.hardwareConcurrency);
    if (slots !== Math.max(1, cores - 1)) fail(`${slots} slots on ${cores} cores`);
    if (training > slots) fail(`${training} runs train at once, more than ${slots}`);
    const caption = await page.textContent('#stats caption');
    if (slots < 6 && !caption.includes(`of 6 runs train at a time`)) fail(`the table's caption says "${caption}"`);
    // Every run goes on, turn by turn: each one's env steps grow after this point.
    await page.waitForTimeout(3000);
    const s0 = await lab(() => walkerLab.table.map((r) => r.steps));
    const t0 = Date.now();
    await page.waitForFunction((s) => walkerLab.table.every((r, i) => r.steps > s[i]), s0, { timeout: 180000 });
    const steps = await lab(() => walkerLab.table.map((r) => r.steps));
    return `${slots} of 6 train at a time (${cores} cores); every run went on within ${((Date.now() - t0) / 1000).toFixed(0)} s: ${s0.join(', ')} → ${steps.join(', ')} env steps`;
  });

  await check('no page errors', () => { if (errors.length) fail(errors.join('; ')); });
} finally {
  await ctx.close();
  dropProfile(dir);
}
finish();
