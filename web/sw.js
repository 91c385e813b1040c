// The offline cache: after the first visit, the page, its wasm, scripts, styles, Blockly's media and the Rescue
// tiles load from this cache when the network (or the classroom server) is gone, so a class keeps simulating,
// reading lessons and checking its work. `cargo xtask serve`/`test` write the built copy (web/dist/sw.js) with
// VERSION, a hash of every file listed, and FILES filled in (xtask/src/offline.rs): a new build is a new cache, and
// the old cache is deleted.
//
// Installing fetches only what the page needs to start (CORE, Blockly's sounds included); the course editor's tiles
// follow when the page asks for them (`fill`), one file at a time, so a class arriving together stays under the
// classroom server's rate limit (a refused file is asked for again after the server's Retry-After).
//
// Online, every request goes to the network as before (nothing stale is shown); the cache answers only when the
// network fails or takes longer than NETWORK_MS. The classroom server's API (/api/) is never cached.
const VERSION = '__VERSION__';
const FILES = __FILES__;
const CACHE = `junior-arena-${VERSION}`;
const NETWORK_MS = 6000;
const PACE_MS = 150;
const CORE = FILES.filter((file) => !file.startsWith('tiles/'));

const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/// Fetches `file` into `cache` unless it is there (then says false: nothing was asked of the server); waits and asks
/// again when the server says too many requests.
async function keep(cache, file) {
  if (await cache.match(file)) return false;
  for (let attempt = 0; attempt < 6; attempt += 1) {
    const response = await fetch(file, { cache: 'no-cache' });
    if (response.ok) { await cache.put(file, response); return true; }
    if (response.status !== 429) throw new Error(`${file}: ${response.status}`);
    await sleep(1000 * Math.max(1, Number(response.headers.get('retry-after')) || 1) * (attempt + 1));
  }
  throw new Error(`${file}: the server kept refusing`);
}

self.addEventListener('message', (event) => {
  if (event.data !== 'fill') return;
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    for (const file of FILES) {
      let fetched;
      try { fetched = await keep(cache, file); } catch { /* offline again, or gone: the next visit fills it */ return; }
      if (fetched) await sleep(PACE_MS);
    }
  })());
});

self.addEventListener('install', (event) => {
  event.waitUntil((async () => {
    const cache = await caches.open(CACHE);
    for (const file of CORE) await keep(cache, file);
    await self.skipWaiting();
  })());
});

self.addEventListener('activate', (event) => {
  event.waitUntil((async () => {
    for (const name of await caches.keys()) {
      if (name.startsWith('junior-arena-') && name !== CACHE) await caches.delete(name);
    }
    await self.clients.claim();
  })());
});

self.addEventListener('fetch', (event) => {
  const request = event.request;
  const url = new URL(request.url);
  if (request.method !== 'GET' || url.origin !== self.location.origin || url.pathname.startsWith('/api/')) return;
  event.respondWith(networkThenCache(request));
});

async function networkThenCache(request) {
  const cached = async () => {
    const cache = await caches.open(CACHE);
    // The app's own page under another address ('/', '/?lesson=…'); the teacher's dashboard is not kept.
    const appPage = request.mode === 'navigate' && !new URL(request.url).pathname.endsWith('.html');
    return (await cache.match(request, { ignoreSearch: true })) ?? (appPage ? await cache.match('index.html') : undefined);
  };
  try {
    const response = await withinTime(fetch(request), NETWORK_MS);
    // Over the classroom server's rate limit (a class arriving at once): the kept copy rather than a refusal.
    if (response.status === 429) return (await cached()) ?? response;
    return response;
  } catch (err) {
    const kept = await cached();
    if (kept) return kept;
    throw err;
  }
}

function withinTime(promise, ms) {
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error('the network did not answer')), ms);
    promise.then((value) => { clearTimeout(timer); resolve(value); }, (err) => { clearTimeout(timer); reject(err); });
  });
}
