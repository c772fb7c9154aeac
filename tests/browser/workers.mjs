// One run's envs across several workers in headless Chromium: on a cross-origin isolating server
// (scripts/static_server.py) a run asked for two workers trains on two, and its episodes are
// those of the same run on one worker, bit for bit (the CSV rows the page keeps); on a plain
// server (a host without headers, like GitHub Pages) the page's service worker isolates it after
// one reload and the run again shares its envs; by default a run asks for the cores less one; with `?isolate=0` the run trains on one worker
// and its row says why.
// Usage: node tests/browser/workers.mjs ISOLATING_URL PLAIN_URL
import { dropProfile, launch, newProfile } from '../../scripts/chromium.mjs';
import assert from 'node:assert/strict';

const [isolating, plain] = [process.argv[2] ?? 'http://127.0.0.1:8080/', process.argv[3]];
assert.ok(plain, 'usage: workers.mjs ISOLATING_URL PLAIN_URL');
const step = (s) => console.log(`workers: ${s}`);
const RUN = 'algo=a2c&preset=tuned&seed=11&run=1';
const EPISODES = 24;

/** Opens `url` in a fresh browser profile; returns its page, the page's state once `ready` holds, and a closer. */
async function open(url, ready) {
  const dir = newProfile('workers');
  const ctx = await launch(dir);
  const page = ctx.pages()[0] ?? (await ctx.newPage());
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  // The service worker's reload replaces the document; wait on the one that stays.
  for (let tries = 0; ; tries++) {
    try {
      await page.waitForFunction(ready, EPISODES, { timeout: 90000 });
      break;
    } catch (e) {
      if (tries > 2 || !/context was destroyed|navigation/i.test(String(e))) throw e;
    }
  }
  const state = await page.evaluate(() => ({
    isolation: walkerLab.isolation,
    row: walkerLab.table[0],
    csv: walkerLab.csv,
    cell: document.querySelector('#stats tbody tr td:nth-child(5)')?.textContent ?? '',
  }));
  return { state, errors, close: async () => { await ctx.close(); dropProfile(dir); } };
}

const trained = (n) => window.walkerLab?.table[0]?.workers !== undefined && walkerLab.csv.split('\n').length > n;
const rows = (csv) => csv.split('\n').filter(Boolean);

// 1. Isolated by the server's headers: two workers, the bits of one.
const two = await open(`${isolating}?${RUN}&workers=2`, trained);
try {
  assert.equal(two.state.isolation.isolated, true, 'the isolating server isolates the page');
  assert.equal(two.state.row.workers, 2, `the run shares its envs with a helper (${two.state.row.workersNote ?? ''})`);
  assert.match(two.state.cell, /\(2 workers\)/, "the run's row says it trains on two workers");
  assert.deepEqual(two.errors, []);
} finally {
  await two.close();
}
const one = await open(`${isolating}?${RUN}&workers=1`, trained);
try {
  assert.equal(one.state.row.workers, 1);
  const [a, b] = [rows(two.state.csv), rows(one.state.csv)];
  const n = Math.min(a.length, b.length);
  assert.ok(n >= EPISODES, `${n} episodes to compare`);
  assert.deepEqual(a.slice(0, n), b.slice(0, n), 'the episodes on two workers are those on one, bit for bit');
  step(`isolated by the server: a run on 2 workers, its first ${n} episodes the same as on 1 worker`);
} finally {
  await one.close();
}

// 2. A plain server: the service worker isolates the page after one reload.
const sw = await open(`${plain}?${RUN}&workers=2`, trained);
try {
  assert.equal(sw.state.isolation.isolated, true, `the service worker isolates the page (${sw.state.isolation.why})`);
  assert.equal(sw.state.row.workers, 2, `the run shares its envs (${sw.state.row.workersNote ?? ''})`);
  assert.deepEqual(sw.errors, []);
  step(`a plain server: isolated by sw.js after one reload, the run on ${sw.state.row.workers} workers`);
} finally {
  await sw.close();
}

// 3. Not isolated (?isolate=0): one worker, and the row says why.
const off = await open(`${plain}?${RUN}&isolate=0&workers=2`, trained);
try {
  assert.equal(off.state.isolation.isolated, false);
  assert.match(off.state.isolation.why, /isolate=0/);
  assert.equal(off.state.row.workers, 1);
  assert.match(off.state.row.workersNote, /one worker, not 2: the page is not cross-origin isolated/);
  assert.match(off.state.cell, /1 worker: why\?/);
  step(`not isolated: one worker, and the row says why ("${off.state.row.workersNote}")`);
} finally {
  await off.close();
}
console.log('workers: ok');
