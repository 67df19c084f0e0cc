// @ts-check
// The live page's service worker: the page, its scripts, styles, icons and the wasm module are
// cached so the companion starts offline. The cache is named by the wasm build's version (the page
// registers `sw.js?v=<version>`), so a new build installs a new cache beside the old one; it is
// not forced on open pages (no skipWaiting, no clients.claim): the new version takes over the
// next time the page starts, never in the middle of a ride.
const VERSION = new URL(self.location.href).searchParams.get("v") ?? "dev";
const CACHE = `veloframe-live-${VERSION}`;
const FILES = [
  "live.html",
  "live.js",
  "live-worker.js",
  "live.css",
  "style.css",
  "ble.js",
  "phone.js",
  "recorder.js",
  "replay.js",
  "reasons.js",
  "wake-lock.js",
  "common.js",
  "worker-requests.js",
  "manifest.webmanifest",
  "icons/icon-192.png",
  "icons/icon-512.png",
  "pkg/full.js",
  "pkg/read-ride.js",
  "pkg/wasm-full/veloframe.js",
  "pkg/wasm-full/veloframe_bg.wasm",
  "vendor/uplot/uPlot.esm.js",
  "vendor/uplot/uPlot.min.css",
];

self.addEventListener("install", (/** @type {any} */ event) => {
  event.waitUntil(
    caches.open(CACHE).then((c) => c.addAll(FILES.map((f) => new Request(f, { cache: "reload" })))),
  );
});

self.addEventListener("activate", (/** @type {any} */ event) => {
  // Old versions' caches go once this version is the active one.
  event.waitUntil(
    caches
      .keys()
      .then((keys) =>
        Promise.all(
          keys
            .filter((k) => k.startsWith("veloframe-live-") && k !== CACHE)
            .map((k) => caches.delete(k)),
        ),
      ),
  );
});

self.addEventListener("fetch", (/** @type {any} */ event) => {
  const request = event.request;
  if (request.method !== "GET") return;
  const url = new URL(request.url);
  if (url.origin !== self.location.origin) return;
  // Cached first (this version's files), the network for anything else.
  event.respondWith(
    caches.open(CACHE).then(async (cache) => {
      const hit = await cache.match(request, { ignoreSearch: true });
      return hit ?? fetch(request);
    }),
  );
});
