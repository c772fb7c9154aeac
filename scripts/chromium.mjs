// Headless Chromium for the page's browser tests (tests/browser/*.mjs) and benches
// (scripts/*_browser.mjs, screenshot.mjs): Debian's chromium ($CHROMIUM if set), driven by
// playwright-core, each run on a fresh profile folder of its own. The flags are those known to
// work on this machine kind (../shared/TOOLCHAIN.md): with the background-networking ones left
// out, Chromium's connections are refused by the closed network. There is no --disable-gpu, which
// would leave the page no GPU path at all.
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const FLAGS = ['--headless', '--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
  '--disable-sync', '--disable-quic'];
/** Added for the page's WebGPU path (wgpu on SwiftShader's Vulkan). */
export const WEBGPU_FLAGS = ['--enable-unsafe-webgpu', '--enable-features=Vulkan', '--use-vulkan=swiftshader', '--use-angle=swiftshader'];

/** A new, empty profile folder under the temp dir, named for `who` (the script). */
export const newProfile = (who) => fs.mkdtempSync(path.join(os.tmpdir(), `walker-lab-${who}-`));

/** Removes a profile folder `newProfile` made. */
export const dropProfile = (dir) => fs.rmSync(dir, { recursive: true, force: true });

/**
 * Chromium on the profile `dir`, with FLAGS and `flags`; the other `options` go to playwright's
 * launchPersistentContext (viewport, acceptDownloads). Unless `tour` is true the guided tour
 * stays closed, as after a first visit (it is tests/browser/lesson.mjs's to test).
 */
export async function launch(dir, { flags = [], tour = false, ...options } = {}) {
  const ctx = await chromium.launchPersistentContext(dir, {
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium', args: [...FLAGS, ...flags], ...options,
  });
  if (!tour) await ctx.addInitScript(() => localStorage.setItem('walkerLab.tour', 'done'));
  return ctx;
}
