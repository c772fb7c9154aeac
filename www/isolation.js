// Cross-origin isolation, which SharedArrayBuffer needs: without it a run trains on one worker
// (www/worker.js says so), with it a run's envs are shared across several (www/shard.js). A host
// that sends COOP/COEP isolates the page itself (scripts/serve.sh's server; Netlify and
// Cloudflare Pages through the site's _headers). Elsewhere (GitHub Pages, a plain static server)
// the service worker ../sw.js adds them, which takes one reload on the first visit: `isolate()`
// registers it, and reloads once it controls the page. `?isolate=0` turns that off.

const TRIED = 'walker-lab-isolation-reload';

/**
 * Resolves with null once the page is isolated, or with why it is not (and will not be); never
 * resolves when the page is about to reload isolated.
 */
export async function isolate() {
  if (self.crossOriginIsolated) {
    sessionStorage.removeItem(TRIED);
    return null;
  }
  if (new URLSearchParams(location.search).get('isolate') === '0') return 'not cross-origin isolated (?isolate=0)';
  if (!self.isSecureContext || !('serviceWorker' in navigator)) {
    return 'not cross-origin isolated: the host sends no COOP/COEP headers, and this browser offers no service worker here (https or localhost only)';
  }
  // Reloaded once already and still not isolated: the service worker cannot help; do not loop.
  if (sessionStorage.getItem(TRIED)) {
    return 'not cross-origin isolated: the service worker (sw.js) did not isolate the page';
  }
  try {
    const controlled = new Promise((resolve) => navigator.serviceWorker.addEventListener('controllerchange', resolve, { once: true }));
    await navigator.serviceWorker.register(new URL('../sw.js', import.meta.url));
    if (!navigator.serviceWorker.controller) await controlled;
  } catch (e) {
    return `not cross-origin isolated: the service worker (sw.js) was refused (${e.message ?? e})`;
  }
  sessionStorage.setItem(TRIED, '1');
  location.reload();
  return new Promise(() => {});
}

/**
 * How many workers share a run's envs: `asked` (the form's `?workers=N`), else 1. A second
 * worker speeds up the env-bound presets only where a core is free for it: on this project's
 * 2-core host the page's drawing takes the other core and tuned A2C trained slower on two workers
 * than on one, and with several runs training at once (the λ sweep) the cores are better spent
 * one run each (docs/browser/README.md). A page that is not isolated still asks: www/worker.js
 * then trains on one and says why in the run's row.
 */
export function workersPerRun(asked) {
  return asked ?? 1;
}
