// The page's look and feel (issue 15 §6) in headless Chromium (Debian's, driven by
// playwright-core), with the study's λ sweep running (six runs, the longest legend labels):
// at 1280×720 nothing in <main> sticks out past the viewport's right edge (no horizontal
// scrolling; the chart and the runs table inside the window), and below 760 px the columns
// stack; the chart's legend and its "solved: 300" label sit outside the data area, also with the
// ghost curves' legend entry switched on; large text (the header's button) makes the page's and
// the chart's fonts bigger, still fits 1280×720, and is remembered after a reload; "Save plot:
// PNG" downloads a PNG (magic bytes, drawn at 2×) and "SVG" an SVG that parses and names every
// run. Every check runs and the failures are listed together at the end.
// Usage: node tests/browser/look.mjs http://127.0.0.1:PORT/
import { dropProfile, launch, newProfile } from '../../scripts/chromium.mjs';
import { checks } from './checks.mjs';
import fs from 'node:fs';

const url = process.argv[2] ?? 'http://127.0.0.1:8080/';
// The page's WebGL2 path, as tests/browser/playground.mjs's first run.
const dir = newProfile('look');
const ctx = await launch(dir, { viewport: { width: 1280, height: 720 }, acceptDownloads: true });
const page = ctx.pages()[0] ?? (await ctx.newPage());
const errors = [];
page.on('pageerror', (e) => errors.push(String(e)));
const { check, fail, finish } = checks('look');
/** Waits for two animation frames, so a change is drawn on the chart. */
const frames = () => page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

/** What sticks out horizontally: the page's scroll width and every element of <main> past the viewport. */
const overflow = () => page.evaluate(() => {
  const vw = document.documentElement.clientWidth;
  const out = [];
  for (const el of document.querySelectorAll('main, main *')) {
    const r = el.getBoundingClientRect();
    if (r.width > 0 && (r.right > vw + 0.5 || r.left < -0.5)) out.push(`${el.tagName.toLowerCase()}${el.id ? `#${el.id}` : ''} [${Math.round(r.left)}, ${Math.round(r.right)}]`);
  }
  const right = (id) => Math.round(document.getElementById(id).getBoundingClientRect().right);
  return { scrollWidth: document.scrollingElement.scrollWidth, vw, out, plot: right('plot'), stats: right('stats') };
});
async function fits(width) {
  const o = await overflow();
  if (o.vw !== width) fail(`the viewport is ${o.vw} px wide, not ${width}`);
  if (o.scrollWidth > width) fail(`the page scrolls sideways: scrollWidth ${o.scrollWidth} > ${width}`);
  if (o.plot > width || o.stats > width) fail(`the chart ends at ${o.plot} px and the runs table at ${o.stats} px, past ${width}`);
  if (o.out.length) fail(`past the viewport: ${o.out.slice(0, 5).join(', ')}${o.out.length > 5 ? ` and ${o.out.length - 5} more` : ''}`);
  return `scrollWidth ${o.scrollWidth}, chart and table end at ${o.plot} and ${o.stats} px`;
}

const intersects = (a, b) => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
/** The chart's legend boxes and its 300 label are outside its data area, inside the canvas, and not on each other. */
/** The legend's entries the page should show: one per run, and one for the ghosts if shown. */
const entries = () => page.evaluate(async () => {
  const { RewardPlot } = await import('./www/plot.js');
  return window.walkerLab.runs + (RewardPlot.of(document.getElementById('plot')).showGhostLegend ? 1 : 0);
});
async function legendOutside(expected) {
  const l = await page.evaluate(() => window.walkerLab.plotLayout);
  if (!l) fail('the page gives no chart layout (window.walkerLab.plotLayout)');
  if (l.legend.length !== expected) fail(`${l.legend.length} legend entries, not ${expected}`);
  for (const b of [...l.legend, { ...l.solved, label: 'solved label' }]) {
    if (intersects(b, l.data)) fail(`"${b.label}" at ${JSON.stringify(b)} is on the data area ${JSON.stringify(l.data)}`);
    if (b.x < 0 || b.y < 0 || b.x + b.w > l.width + 0.5 || b.y + b.h > l.height + 0.5) fail(`"${b.label}" is outside the canvas (${l.width}×${l.height})`);
  }
  l.legend.forEach((a, i) => l.legend.slice(i + 1).forEach((b) => { if (intersects(a, b)) fail(`"${a.label}" and "${b.label}" overlap`); }));
  return `${l.legend.length} entries in ${new Set(l.legend.map((b) => b.y)).size} rows above the data area at y ${Math.round(l.data.y)}`;
}

try {
  await page.goto(url);
  await page.waitForFunction(() => window.walkerLab && document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
  // The study's λ sweep: six runs labelled like "ppo (tuned), λ 0.97, seed 1".
  await page.click('#sweep');
  await page.waitForFunction(() => window.walkerLab.runs === 6 && window.walkerLab.points > 0, null, { timeout: 180000 });
  await frames();
  const labels = await page.evaluate(() => [...document.querySelectorAll('#stats tbody tr td:first-child')].map((td) => td.textContent.trim()));
  console.log(`look: the λ sweep is running: ${labels.join(' | ')}`);

  await check('at 1280×720 nothing in main overflows the viewport', () => fits(1280));
  await check('the legend and the 300 label are outside the data area', async () => legendOutside(await entries()));
  await check('the ghost curves\' legend entry and layer', async () => {
    const r = await page.evaluate(async () => {
      const { RewardPlot } = await import('./www/plot.js');
      const plot = RewardPlot.of(document.getElementById('plot'));
      window.pageGhosts = [plot.ghosts, plot.showGhostLegend]; // the page's own, put back after
      const x = { steps: [0, 1000, 2000, 4000], episodes: [1, 5, 10, 20], iterations: [1, 2, 3, 4] };
      plot.ghosts = [{ colour: '#123456', x, mean: [-100, -90, -80, -60], lo: [-120, -110, -100, -90], hi: [-80, -70, -60, -40] }];
      plot.showGhostLegend = true;
      plot.dirty = true;
      const svg = plot.toSvg('steps');
      return { label: plot.ghostLabel, drawn: svg.includes('stroke="#123456"') && svg.includes('fill="#123456"') };
    });
    try {
      await frames();
      const l = await page.evaluate(() => window.walkerLab.plotLayout);
      if (l.legend.at(-1)?.label !== r.label) fail(`the legend's last entry is "${l.legend.at(-1)?.label}", not "${r.label}"`);
      if (!r.drawn) fail('the default drawBehind did not draw the ghost\'s mean and band');
      return await legendOutside(7);
    } finally {
      await page.evaluate(async () => {
        const { RewardPlot } = await import('./www/plot.js');
        const plot = RewardPlot.of(document.getElementById('plot'));
        [plot.ghosts, plot.showGhostLegend, plot.dirty] = [...window.pageGhosts, true];
      });
    }
  });
  await check('below 760 px the columns stack', async () => {
    await page.setViewportSize({ width: 700, height: 720 });
    await frames();
    const r = await page.evaluate(() => ['left', 'centre', 'right'].map((id) => document.getElementById(id).getBoundingClientRect()));
    await page.setViewportSize({ width: 1280, height: 720 });
    await frames();
    if (!(r[1].top >= r[0].bottom && r[2].top >= r[1].bottom)) fail(`the sections are not one under the other: tops ${r.map((b) => Math.round(b.top))}, bottoms ${r.map((b) => Math.round(b.bottom))}`);
    return `tops at ${r.map((b) => Math.round(b.top)).join(', ')} px`;
  });

  const small = await page.evaluate(() => ({ body: parseFloat(getComputedStyle(document.body).fontSize), stats: parseFloat(getComputedStyle(document.getElementById('stats')).fontSize), plot: window.walkerLab.plotLayout?.font }));
  await check('large text makes the page\'s and the chart\'s fonts bigger', async () => {
    await page.click('#large-text');
    await frames();
    const big = await page.evaluate(() => ({ body: parseFloat(getComputedStyle(document.body).fontSize), stats: parseFloat(getComputedStyle(document.getElementById('stats')).fontSize), plot: window.walkerLab.plotLayout?.font, pressed: document.getElementById('large-text').getAttribute('aria-pressed') }));
    if (big.pressed !== 'true') fail(`the button is not shown pressed (aria-pressed ${big.pressed})`);
    for (const k of ['body', 'stats', 'plot']) if (!(big[k] >= small[k] * 1.2)) fail(`the ${k} font went from ${small[k]} to ${big[k]} px`);
    return `body ${small.body} → ${big.body} px, runs table ${small.stats} → ${big.stats} px, chart ${small.plot} → ${big.plot} px`;
  });
  await check('with large text, at 1280×720 nothing in main overflows the viewport', () => fits(1280));
  await check('with large text, the legend and the 300 label are outside the data area', async () => legendOutside(await entries()));
  await check('large text is remembered after a reload', async () => {
    await page.reload();
    await page.waitForFunction(() => window.walkerLab && document.getElementById('view-status').textContent.length > 0, null, { timeout: 30000 });
    if (!(await page.evaluate(() => document.body.classList.contains('large-text')))) fail('the page came back with normal text');
    await page.click('#large-text');
    if (await page.evaluate(() => document.body.classList.contains('large-text'))) fail('a second click did not turn it off');
    return 'on after the reload, off after a click';
  });

  // The runs come back after the reload (saved in IndexedDB); wait for their curves again. Six
  // workers first replay their checkpoints' episodes at once, then train in turns (one at a
  // time on two cores), so on a loaded machine the first new episode can take minutes.
  await page.waitForFunction(() => window.walkerLab.runs > 0 && window.walkerLab.curves > 0, null, { timeout: 240000 }).catch(async (e) => {
    console.log('look: after the reload:', JSON.stringify(await page.evaluate(() => ({ runs: window.walkerLab.runs, table: window.walkerLab.table, note: document.getElementById('saved-note').textContent, url: location.href }))));
    throw e;
  });
  await frames();
  const save = async (button) => {
    const [download] = await Promise.all([page.waitForEvent('download', { timeout: 30000 }), page.click(button)]);
    return { name: download.suggestedFilename(), bytes: fs.readFileSync(await download.path()) };
  };
  await check('"Save plot: PNG" downloads a PNG drawn at twice its size', async () => {
    const { name, bytes } = await save('#save-png');
    if (name !== 'walker-lab-rewards.png') fail(`the file is called ${name}`);
    if (!bytes.subarray(0, 8).equals(Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]))) fail(`not a PNG: it starts ${bytes.subarray(0, 8).toString('hex')}`);
    const [w, h] = [bytes.readUInt32BE(16), bytes.readUInt32BE(20)];
    if (w < 1600 || h < 800) fail(`${w}×${h} pixels, too small for a slide`);
    return `${name}, ${w}×${h}, ${bytes.length.toLocaleString()} bytes`;
  });
  await check('"SVG" downloads an SVG that parses and names every run', async () => {
    const { name, bytes } = await save('#save-svg');
    if (name !== 'walker-lab-rewards.svg') fail(`the file is called ${name}`);
    const parsed = await page.evaluate((text) => {
      const doc = new DOMParser().parseFromString(text, 'image/svg+xml');
      const error = doc.querySelector('parsererror');
      return { error: error?.textContent ?? null, root: doc.documentElement.localName, texts: [...doc.querySelectorAll('text')].map((t) => t.textContent) };
    }, bytes.toString('utf8'));
    if (parsed.error || parsed.root !== 'svg') fail(`it does not parse as SVG: ${parsed.error ?? parsed.root}`);
    const rows = await page.evaluate(() => [...document.querySelectorAll('#stats tbody tr td:first-child')].map((td) => td.textContent.trim()));
    if (rows.length === 0) fail('no runs in the table to look for');
    for (const row of rows) if (!parsed.texts.some((t) => t.length > 8 && row.startsWith(t))) fail(`no legend label for the run "${row}"`);
    for (const t of ['solved: ', 'env steps']) if (!parsed.texts.some((s) => s.startsWith(t))) fail(`no "${t}" text`);
    return `${name}, ${bytes.length.toLocaleString()} bytes, ${parsed.texts.length} texts, all ${rows.length} runs' labels`;
  });
  await check('a link with ?large=1 opens in large text, ?large=0 in normal text', async () => {
    const large = [];
    for (const v of ['1', '0']) {
      await page.goto(`${url}?large=${v}`);
      await page.waitForFunction(() => window.walkerLab, null, { timeout: 30000 });
      large.push(await page.evaluate(() => document.body.classList.contains('large-text')));
    }
    if (large[0] !== true || large[1] !== false) fail(`large text was ${large[0]} with ?large=1 and ${large[1]} with ?large=0`);
  });
  await check('no page errors', () => { if (errors.length) fail(errors.join('; ')); });
} finally {
  await ctx.close();
  dropProfile(dir);
}
finish();
