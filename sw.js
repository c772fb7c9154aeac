// Cross-origin isolation where the host cannot send headers (GitHub Pages, a plain static
// server): this service worker answers the page's own requests with the host's responses plus
// the two headers that isolate a page (COOP same-origin, COEP require-corp) and CORP for its
// files. An isolated page has SharedArrayBuffer, which a run needs to share its envs across
// workers (www/worker.js, www/shard.js). www/isolation.js registers it and reloads once. It
// lives at the site's root so that its scope covers index.html. Other origins pass untouched.
self.addEventListener('install', () => self.skipWaiting());
self.addEventListener('activate', (event) => event.waitUntil(self.clients.claim()));

self.addEventListener('fetch', (event) => {
  const request = event.request;
  if (new URL(request.url).origin !== self.location.origin) return;
  // A request the browser may only answer from its cache cannot go to the network here.
  if (request.cache === 'only-if-cached' && request.mode !== 'same-origin') return;
  event.respondWith(fetch(request).then((response) => {
    if (response.status === 0) return response; // opaque: nothing to add to
    const headers = new Headers(response.headers);
    headers.set('Cross-Origin-Opener-Policy', 'same-origin');
    headers.set('Cross-Origin-Embedder-Policy', 'require-corp');
    headers.set('Cross-Origin-Resource-Policy', 'same-origin');
    return new Response(response.body, { status: response.status, statusText: response.statusText, headers });
  }));
});
