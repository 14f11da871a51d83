// Pomcheck's service worker: makes the site work offline after the first visit. It lives at the
// site root so that its scope covers index.html (a worker under www/ could not control the page
// without a Service-Worker-Allowed header, which a plain static file server does not send).
// Strategy: network first, falling back to the cache, so a redeployed site is picked up at once
// when online and the last copy is served offline; the whole site is precached on install.
const CACHE = 'pomcheck-v4';
const SITE = [
  './', './index.html', './www/style.css', './www/main.js', './www/api.js', './www/worker.js',
  './www/draw-worker.js', './www/hash.js', './www/format.js', './www/files.js', './www/batch.js', './www/teach.js', './www/constants.js',
  './www/views/automaton.js', './www/views/plots.js', './www/views/rollout.js', './www/views/batch.js',
  './www/views/controller.js', './www/views/play.js', './www/pkg/pomcheck.js', './www/pkg/pomcheck_bg.wasm',
  './www/models/index.json', './www/models/tiger.pomdp', './www/models/tiger.labels.json',
  './www/models/hallway.pomdp', './www/models/hallway.labels.json',
  './www/models/refuel-06.prism', './www/models/refuel-06.props', './www/models/grid-10.prism', './www/models/grid-10.props',
  './www/models/nrp-8.prism', './www/models/nrp-8.props', './www/vendor/viz.js', './www/vendor/uPlot.esm.js', './www/vendor/uPlot.min.css',
];

self.addEventListener('install', (event) => {
  event.waitUntil(caches.open(CACHE).then((cache) => cache.addAll(SITE)).then(() => self.skipWaiting()));
});

self.addEventListener('activate', (event) => {
  event.waitUntil(caches.keys()
    .then((keys) => Promise.all(keys.filter((k) => k !== CACHE).map((k) => caches.delete(k))))
    .then(() => self.clients.claim()));
});

self.addEventListener('fetch', (event) => {
  const { request } = event;
  if (request.method !== 'GET' || new URL(request.url).origin !== self.location.origin) return;
  event.respondWith(fetch(request).then((response) => {
    if (response.ok) {
      const copy = response.clone();
      caches.open(CACHE).then((cache) => cache.put(request, copy));
    }
    return response;
  }).catch(() => caches.match(request, { ignoreSearch: true }).then((hit) => hit ?? Response.error())));
});
