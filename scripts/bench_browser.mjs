// Training throughput in the browser: for each algorithm × preset, one run in its worker for
// a fixed wall time, then the page's own env steps/s (steps / seconds inside Trainer.train).
// Usage (with the page served): node scripts/bench_browser.mjs http://127.0.0.1:8080/ [seconds] [--json]
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

const argv = process.argv.slice(2).filter((a) => !a.startsWith('--'));
const json = process.argv.includes('--json');
const [url = 'http://127.0.0.1:8080/', seconds = '20'] = argv;
const args = ['--headless', '--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
  '--disable-sync', '--disable-quic', '--disable-gpu'];
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'walker-lab-bench-'));
const ctx = await chromium.launchPersistentContext(dir, { executablePath: '/usr/bin/chromium', args });
const page = ctx.pages()[0] ?? (await ctx.newPage());
for (const algo of ['q-learning', 'a2c', 'ppo']) {
  for (const preset of ['paper', 'tuned']) {
    await page.goto(`${url}?algo=${algo}&preset=${preset}&seed=1&run=1`);
    await page.waitForTimeout(Number(seconds) * 1000);
    const r = await page.evaluate(() => ({ steps: window.walkerLab.run.steps, seconds: window.walkerLab.run.seconds, sps: window.walkerLab.run.sps }));
    if (json) console.log(JSON.stringify({ bench: 'browser_train', algo, preset, ...r }));
    else console.log(`browser train ${algo.padEnd(10)} ${preset.padEnd(5)}: ${r.steps} env steps in ${r.seconds.toFixed(1)} s of training: ${Math.round(r.sps)} env steps/s (one worker)`);
  }
}
await ctx.close();
fs.rmSync(dir, { recursive: true, force: true });
