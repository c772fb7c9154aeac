// The playground end to end in headless Chromium (Debian's, driven by playwright-core):
// the page shows the walker (pixel check), a PPO run starts and reward points appear, λ changes
// mid-run and the run continues, an invalid λ is refused with a message next to its field, and
// the study's λ sweep starts six runs whose curves appear side by side, and a bad link is named
// field by field while the page still starts; saved runs survive a reload (with the same
// episodes as a run never interrupted), a killed worker is shown as crashed and restarts from its
// checkpoint, and corrupt saved entries are refused with a message.
// It runs once per GPU path: `webgl2` (Chromium's default headless flags, where WebGPU gives no
// adapter and wgpu falls back to WebGL2 on SwiftShader) and `webgpu` (WebGPU on SwiftShader's
// Vulkan); the page must report the path it drew with.
// Usage: node tests/browser/playground.mjs http://127.0.0.1:PORT/ [webgl2|webgpu]
import { WEBGPU_FLAGS, dropProfile, launch, newProfile } from '../../scripts/chromium.mjs';
import assert from 'node:assert/strict';
import fs from 'node:fs';

const url = process.argv[2] ?? 'http://127.0.0.1:8080/';
const gpu = process.argv[3] ?? 'webgl2';
const expected = { webgl2: 'WebGL2', webgpu: 'WebGPU' }[gpu];
assert.ok(expected, `GPU path must be webgl2 or webgpu, got ${gpu}`);
const dir = newProfile('chromium');
// The same profile each time: a relaunch below is a browser restart, with the page's storage kept.
const start = () => launch(dir, { flags: gpu === 'webgpu' ? WEBGPU_FLAGS : [], viewport: { width: 1600, height: 900 } });
let ctx = await start();
let page = ctx.pages()[0] ?? (await ctx.newPage());
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
const step = (s) => console.log(`browser (${gpu}): ${s}`);

try {
  await page.goto(url);
  await page.waitForFunction(() => document.getElementById('view-status').textContent.startsWith('watching'), null, { timeout: 30000 });
  const firstFrame = await page.evaluate(() => window.walkerLab.firstFrameMs);
  step(`page loaded, the shipped walker is playing; first frame ${Math.round(firstFrame)} ms after navigation`);
  const renderer = await page.evaluate(() => window.walkerLab.renderer);
  assert.equal(renderer, expected, `drawn with ${expected}: ${await page.locator('#renderer').textContent()}`);
  step(`${await page.locator('#renderer').textContent()}`);

  // The canvas shows the walker: the hull's purple (127, 51, 229) is on screen.
  const shot = await page.locator('#view').screenshot();
  fs.mkdirSync('target', { recursive: true });
  fs.writeFileSync(`target/browser-${gpu}-view.png`, shot); // kept for a look after a failure
  const purple = await page.evaluate(async (b64) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const c = new OffscreenCanvas(img.width, img.height);
    const g = c.getContext('2d');
    g.drawImage(img, 0, 0);
    const d = g.getImageData(0, 0, img.width, img.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 127) < 12 && Math.abs(d[i + 1] - 51) < 12 && Math.abs(d[i + 2] - 229) < 12) n++;
    return n;
  }, shot.toString('base64'));
  assert.ok(purple > 200, `the hull is drawn (${purple} purple pixels)`);
  step(`the canvas shows the walker (${purple} hull pixels)`);

  // An invalid λ is refused with a message next to the field, before any run.
  await page.selectOption('#algo', 'ppo');
  await page.fill('#lambda', '1.5');
  await page.click('#start');
  const err = await page.locator('[data-knob="lambda"] .err').textContent();
  assert.match(err, /lambda must be in \[0, 1\], got 1.5/);
  assert.equal(await page.evaluate(() => window.walkerLab.run), null, 'no run started');
  step(`invalid λ refused: "${err}"`);

  // Start PPO; reward points appear.
  await page.fill('#lambda', '0.95');
  await page.click('#start');
  await page.waitForFunction(() => window.walkerLab.points > 3, null, { timeout: 60000 });
  const before = await page.evaluate(() => window.walkerLab.run.steps);
  step(`PPO run: ${await page.evaluate(() => window.walkerLab.points)} episodes plotted after ${before} env steps`);

  // Change λ mid-run: applied, and the run continues.
  await page.fill('#lambda', '0.8');
  await page.click('#apply');
  await page.waitForFunction(() => /applied to .*: λ 0.8,/.test(document.getElementById('form-error').textContent), null, { timeout: 10000 });
  await page.waitForFunction((b) => window.walkerLab.run.steps > b + 4096, before, { timeout: 60000 });
  step('λ changed to 0.8 mid-run; training continued');

  // An invalid λ mid-run is refused and the run goes on.
  await page.fill('#lambda', '-1');
  await page.click('#apply');
  assert.match(await page.locator('[data-knob="lambda"] .err').textContent(), /lambda must be in/);
  const mid = await page.evaluate(() => window.walkerLab.run.steps);
  await page.waitForFunction((b) => window.walkerLab.run.steps > b, mid, { timeout: 30000 });
  step('invalid λ mid-run refused; training continued');

  // The chart's x axis switches to iterations.
  await page.selectOption('#xmode', 'iterations');
  await page.waitForTimeout(200);

  // The study's λ sweep: six fresh agents, several curves overlaid.
  await page.fill('#lambda', '');
  await page.click('#sweep');
  await page.waitForFunction(() => window.walkerLab.runs === 6, null, { timeout: 10000 });
  await page.waitForFunction(() => window.walkerLab.curves >= 3, null, { timeout: 120000 });
  step(`the λ sweep runs ${await page.evaluate(() => window.walkerLab.runs)} workers; ${await page.evaluate(() => window.walkerLab.curves)} curves drawn`);

  // The configuration lives in the URL: a link fills the form.
  await page.goto(`${url}?algo=a2c&preset=paper&lambda=0.9&gamma=0.98&seed=7&hardcore=1`);
  await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
  const form = await page.evaluate(() => ['algo', 'preset', 'lambda', 'gamma', 'seed'].map((id) => document.getElementById(id).value).concat(document.getElementById('hardcore').checked));
  assert.deepEqual(form, ['a2c', 'paper', '0.9', '0.98', '7', true]);
  await page.fill('#lambda', '0.7');
  await page.dispatchEvent('#lambda', 'input');
  assert.match(page.url(), /lambda=0.7/);
  step('a link reproduces the form, and edits update the link');

  // A bad link names each bad field with its value, and the page still initialises with the
  // defaults there (it used to stop at `unknown algorithm ""`).
  await page.goto(`${url}?algo=zzz&preset=yyy&hardcore=2&renderer=vga&lambda=0.9`);
  await page.waitForFunction(() => document.getElementById('view-status').textContent.startsWith('watching'), null, { timeout: 30000 });
  const note = await page.locator('#form-error').textContent();
  for (const part of ['algo: "zzz" is not ppo, a2c or q-learning', 'preset: "yyy" is not tuned or paper', 'hardcore: "2" is not 0 or 1', 'renderer: "vga" is not auto, webgl2 or canvas2d']) {
    assert.ok(note.includes(part), `the page names ${part}: ${note}`);
  }
  assert.deepEqual(await page.evaluate(() => ['algo', 'preset', 'lambda'].map((id) => document.getElementById(id).value)), ['ppo', 'tuned', '0.9']);
  step(`a bad link is named and the page runs: ${note}`);

  // URL fuzz: random links (every field and flag, junk keys, hostile values) through the form
  // as Start reads it. None throws; each complaint names its field; a refused form shows why.
  const FUZZ_CASES = 2000;
  const fuzz = await page.evaluate((n) => {
    let seed = 12345;
    const rand = (k) => { seed = (seed * 1103515245 + 12345) % 2147483648; return seed % k; };
    const keys = ['algo', 'preset', 'lambda', 'lr', 'gamma', 'seed', 'hardcore', 'run', 'renderer', 'zzz', ''];
    const values = ['', 'ppo', 'a2c', 'q-learning', 'paper', 'tuned', '0', '1', '2', '-1', '0.5', '1e40', '-0', 'NaN',
      'Infinity', '-Infinity', '1e-45', '0x10', ' 0.9 ', '9007199254740993', 'x'.repeat(100), '<b>é</b>', '%00', '\u0000', 'webgl2', 'canvas2d'];
    const out = { cases: 0, failures: [] };
    for (let i = 0; i < n; i++) {
      const q = new URLSearchParams();
      for (let j = rand(6); j > 0; j--) q.append(keys[rand(keys.length)], values[rand(values.length)]);
      let r;
      try {
        r = window.walkerLab.loadUrl(`?${q}`);
      } catch (e) {
        out.failures.push(`?${q}: threw ${e}`);
        continue;
      }
      out.cases++;
      for (const e of r.errors) {
        const key = e.split(':')[0];
        if (!q.has(key)) out.failures.push(`?${q}: "${e}" names no key of the link`);
      }
      if (!r.ok && r.shown.length === 0 && !document.getElementById('form-error').textContent) out.failures.push(`?${q}: refused without a message`);
    }
    window.walkerLab.loadUrl(location.search);
    return out;
  }, FUZZ_CASES);
  assert.deepEqual(fuzz.failures.slice(0, 5), [], `${fuzz.failures.length} of ${FUZZ_CASES} random links went wrong`);
  assert.equal(fuzz.cases, FUZZ_CASES);
  step(`${fuzz.cases} random links: none threw, every complaint named its field`);

  // Saved runs (IndexedDB): Forget clears them; a reload mid-run brings the run back with its
  // curve, it keeps training, and its episodes equal those of the same run never interrupted.
  await page.click('#forget');
  await page.waitForFunction(() => window.walkerLab.runs === 0 && /forgotten/.test(document.getElementById('saved-note').textContent));
  const cfgUrl = `${url}?algo=ppo&preset=tuned&seed=3`;
  await page.goto(cfgUrl);
  await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
  await page.click('#start');
  await page.waitForFunction(() => window.walkerLab.table[0]?.savedSteps >= 4096, null, { timeout: 120000 });
  const saved = await page.evaluate(() => window.walkerLab.table[0]);
  await page.reload();
  await page.waitForFunction(() => window.walkerLab?.runs === 1 && window.walkerLab.points > 0, null, { timeout: 30000 });
  const back = await page.evaluate(() => ({ row: window.walkerLab.table[0], note: document.getElementById('saved-note').textContent }));
  assert.equal(back.row.id, saved.id, 'the same run came back');
  assert.ok(back.row.steps >= saved.savedSteps, `it resumes from its checkpoint (${back.row.steps} ≥ ${saved.savedSteps})`);
  assert.match(back.note, /1 saved run restored/);
  await page.waitForFunction((s) => window.walkerLab.table[0].steps > s + 4096, back.row.steps, { timeout: 120000 });
  await page.click('#pause');
  await page.waitForTimeout(500);
  const reloaded = await page.evaluate(() => ({ csv: window.walkerLab.csv, steps: window.walkerLab.table[0].steps, iteration: window.walkerLab.run.iteration }));
  step(`reload mid-run: the run came back at ${back.row.steps} env steps (saved at ${saved.savedSteps}) and trained on to ${reloaded.steps}`);

  // The same run never interrupted, to the same step: the same episodes, bit for bit.
  await page.click('#forget');
  await page.waitForFunction(() => window.walkerLab.runs === 0);
  await page.click('#start');
  await page.waitForFunction((s) => window.walkerLab.table[0]?.steps >= s, reloaded.steps, { timeout: 120000 });
  await page.click('#pause');
  await page.waitForTimeout(500);
  const straight = await page.evaluate(() => window.walkerLab.csv);
  // An iteration's episodes are posted when it ends, so compare those of the iterations the
  // reloaded run finished (the uninterrupted one, paused at least as far on, finished them too).
  const upTo = (csv, it) => csv.split('\n').filter((l) => l && Number(l.split(',')[2]) < it);
  const a = upTo(reloaded.csv, reloaded.iteration), b = upTo(straight, reloaded.iteration);
  assert.ok(a.length > 10, `enough episodes to compare (${a.length})`);
  assert.deepEqual(a, b, 'the reloaded run has the episodes of the uninterrupted one');
  step(`its ${a.length} episodes equal the uninterrupted run's, row for row`);

  // A killed worker: the run is marked crashed and restarts from its last checkpoint.
  await page.click('#pause');
  await page.waitForFunction(() => window.walkerLab.table[0].saved, null, { timeout: 30000 });
  await page.evaluate(() => window.walkerLab.killWorker());
  await page.waitForFunction(() => /stopped answering/.test(window.walkerLab.table[0].crashed ?? ''), null, { timeout: 60000 });
  assert.match(await page.locator('#stats').textContent(), /crashed: its worker stopped answering/);
  await page.click('[data-restart="0"]');
  const restartedAt = await page.evaluate(() => window.walkerLab.table[0].steps);
  await page.waitForFunction((s) => window.walkerLab.table[0].crashed === null && window.walkerLab.table[0].steps > s, restartedAt, { timeout: 60000 });
  step('a killed worker is shown as crashed and restarts from its checkpoint');

  // *Check for solved*: ticked by a link's ?eval=1, a run scores its policy every 204,800 env
  // steps; the scores are saved with its checkpoints, come back after a reload, and the resumed
  // run goes on evaluating (its config keeps the box). One GPU path is enough for this.
  if (gpu === 'webgl2') {
    await page.click('#forget');
    await page.waitForFunction(() => window.walkerLab.runs === 0 && /forgotten/.test(document.getElementById('saved-note').textContent));
    await page.goto(`${url}?algo=a2c&preset=tuned&seed=5&eval=1`);
    await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
    assert.equal(await page.isChecked('#eval'), true, '?eval=1 ticks the box');
    await page.click('#start');
    await page.waitForFunction(() => window.walkerLab.table[0]?.savedEvaluation !== null, null, { timeout: 120000 });
    const scored = await page.evaluate(() => window.walkerLab.table[0].savedEvaluation);
    assert.ok(Number.isFinite(scored.mean) && scored.steps >= 204800, `an evaluation was saved: ${JSON.stringify(scored)}`);
    // A policy this young cannot solve: under the page's rule (www/evaluation.js's EVAL_STOP,
    // `likely`) its evaluation gives up after the first block of 10, where the bound alone
    // would still play on (ten episodes at ~70 leave 300 within reach), and says why.
    assert.ok(scored.stoppedEarly === true && scored.episodes === 10, `the first evaluation gives up after 10 episodes: ${JSON.stringify(scored)}`);
    assert.equal(scored.reason, 'a solving mean is unlikely');
    await page.reload();
    await page.waitForFunction(() => window.walkerLab?.runs === 1 && window.walkerLab.table[0].evaluation !== null, null, { timeout: 30000 });
    const kept = await page.evaluate(() => window.walkerLab.table[0].evaluation);
    assert.ok(kept.steps >= scored.steps, `the saved score came back (${JSON.stringify(kept)}, saved ${JSON.stringify(scored)})`);
    assert.match(await page.locator('#stats').textContent(), /evaluated -?\d+\.\d over \d+ episodes, stopped/, "the run's row shows its score after the reload");
    await page.waitForFunction((s) => (window.walkerLab.table[0].evaluation?.steps ?? 0) > s, kept.steps, { timeout: 120000 });
    const next = await page.evaluate(() => window.walkerLab.table[0].evaluation);
    step(`check for solved: scored ${scored.mean.toFixed(1)} over ${scored.episodes} episodes at ${scored.steps} env steps, kept across a reload, then ${next.mean.toFixed(1)} over ${next.episodes} at ${next.steps}`);
    await page.click('#forget');
    await page.waitForFunction(() => window.walkerLab.runs === 0 && /forgotten/.test(document.getElementById('saved-note').textContent));
    await page.goto(cfgUrl);
    await page.waitForFunction(() => document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
    assert.equal(await page.isChecked('#eval'), false, 'without ?eval=1 the box is clear');
  }

  // Corrupt saved entries are refused with a message; the page still starts.
  await page.evaluate(async () => {
    const db = await new Promise((ok, no) => { const r = indexedDB.open('walker-lab', 1); r.onsuccess = () => ok(r.result); r.onerror = () => no(r.error); });
    const tx = db.transaction('runs', 'readwrite');
    const cfg = { algo: 'ppo', preset: 'tuned', seed: 9, hardcore: false, overrides: {} };
    tx.objectStore('runs').put({ id: 1, cfg, csv: '', row: { steps: 100 }, checkpoint: '{"format":"walker-lab-checkpoint","version":1,"alg' });
    tx.objectStore('runs').put({ id: 2, bogus: true });
    tx.objectStore('runs').put({ id: 3, cfg, csv: '', row: { steps: 100, evaluation: { steps: 'x', mean: 1 } }, checkpoint: null });
    await new Promise((ok) => { tx.oncomplete = ok; });
  });
  await page.reload();
  await page.waitForFunction(() => document.getElementById('view-status').textContent.startsWith('watching'), null, { timeout: 30000 });
  await page.waitForFunction(() => window.walkerLab.table.some((r) => /checkpoint was refused/.test(r.crashed ?? '')), null, { timeout: 30000 });
  const refusedNote = await page.locator('#saved-note').textContent();
  assert.match(refusedNote, /saved run 2: no config/, refusedNote);
  assert.match(refusedNote, /saved run 3: row field evaluation\.steps is "x", not a number/, refusedNote);
  step(`corrupt saved entries are refused by name: ${refusedNote}`);
  await page.click('#forget');

  // A storage quota too small for every checkpoint (set through the DevTools protocol): the
  // oldest runs' checkpoints go first, the page says so, and the runs go on.
  const cdp = await ctx.newCDPSession(page);
  const origin = new URL(url).origin;
  await cdp.send('Storage.overrideQuotaForOrigin', { origin, quotaSize: 1.5 * 1024 * 1024 });
  await page.click('#start');
  await page.fill('#seed', '4');
  await page.click('#start');
  await page.waitForFunction(() => /storage is full/.test(document.getElementById('form-error').textContent), null, { timeout: 120000 });
  const full = await page.locator('#form-error').textContent();
  const stepsThen = await page.evaluate(() => window.walkerLab.table.map((r) => r.steps));
  await page.waitForFunction((b) => window.walkerLab.table.every((r, i) => r.steps > b[i]), stepsThen, { timeout: 60000 });
  step(`storage quota of 1.5 MB: "${full}"; both runs go on`);
  await cdp.send('Storage.overrideQuotaForOrigin', { origin });
  await page.click('#forget');

  // A browser restart (the same profile, a new browser process): the run comes back.
  await page.click('#start');
  // `saved` is true once a checkpoint's write has committed (strict durability: on disk).
  await page.waitForFunction(() => window.walkerLab.table[0]?.saved, null, { timeout: 60000 }).catch(async (e) => {
    const seen = await page.evaluate(() => ({ table: window.walkerLab.table, error: document.getElementById('form-error')?.textContent }));
    throw new Error(`the new run's checkpoint was never committed: ${JSON.stringify(seen)} (${e.message})`);
  });
  const id = await page.evaluate(() => window.walkerLab.table[0].id);
  await ctx.close();
  ctx = await start();
  page = ctx.pages()[0] ?? (await ctx.newPage());
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.walkerLab?.runs === 1 && window.walkerLab.table[0].steps > 0, null, { timeout: 30000 }).catch(async (e) => {
    const seen = await page.evaluate(() => ({ runs: window.walkerLab?.runs, table: window.walkerLab?.table, note: document.getElementById('saved-note')?.textContent, error: document.getElementById('form-error')?.textContent }));
    throw new Error(`after a browser restart the run is not back: ${JSON.stringify(seen)} (${e.message})`);
  });
  assert.equal(await page.evaluate(() => window.walkerLab.table[0].id), id, 'the same run after a browser restart');
  step('after a browser restart the run is back');
  await page.click('#forget');

  assert.deepEqual(errors, [], 'no page errors');
  console.log('browser tests ok');
} finally {
  await ctx.close();
  dropProfile(dir);
}
