// Takes the README's screenshot of the playground, the whole page: the study's λ sweep of PPO
// with the study's settings (six runs, each with its ghost from the report) trained for a while,
// the λ lens on the selected run, the study's findings, the shipped walker playing. Usage (with the page served, e.g.
// by scripts/serve.sh):
//   node scripts/screenshot.mjs http://127.0.0.1:8080/ docs/screenshot.png [seconds]
import { dropProfile, launch, newProfile } from './chromium.mjs';

const [url = 'http://127.0.0.1:8080/', out = 'docs/screenshot.png', seconds = '40'] = process.argv.slice(2);
const dir = newProfile('shot');
const ctx = await launch(dir, { viewport: { width: 1400, height: 900 } });
const page = ctx.pages()[0] ?? (await ctx.newPage());
await page.goto(`${url}?algo=ppo&preset=paper&seed=1`);
await page.waitForTimeout(1000);
await page.click('#sweep');
await page.waitForTimeout(Number(seconds) * 1000);
await page.screenshot({ path: out, fullPage: true });
await ctx.close();
dropProfile(dir);
console.log(`wrote ${out}`);
