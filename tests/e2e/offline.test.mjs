/**
 * Offline and updates (src/serviceWorker.ts, vite.config.ts's VitePWA): the built page, visited once,
 * works with the network off; a new model bundle is picked up on the next visit and replaces the old
 * one in the cache; nothing but the precache list is ever cached.
 *
 * Two builds of the working tree: A (public/ as it is) and B (public/ with the bundle's manifest id
 * changed, as a new bundle would have), served in turn under one URL by a static server with the
 * page's isolation headers (a `current` symlink switched from A to B).
 * Run: node --test tests/e2e/offline.test.mjs
 */
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { startServer } from '../../bench/chromium.mjs';
import { dragChip, waitGenerated, appReady } from './appHelpers.mjs';
import { buildOnce, hookReady, launchBrowser, OUT_DIR, ROOT, screenshot, waitMs } from './harness.mjs';

const VITE = path.join(ROOT, 'node_modules/vite/bin/vite.js');
const NEXT_ID_SUFFIX = '-next';

/** Build B: public/ copied with models/manifest.json's id changed (the files are the same). */
function buildNext(dir) {
  const pub = path.join(dir, 'public');
  fs.cpSync(path.join(ROOT, 'public'), pub, { recursive: true });
  const mf = path.join(pub, 'models/manifest.json');
  const m = JSON.parse(fs.readFileSync(mf, 'utf8'));
  m.id += NEXT_ID_SUFFIX;
  fs.writeFileSync(mf, JSON.stringify(m, null, 1));
  const out = path.join(dir, 'dist');
  const r = spawnSync(process.execPath, [VITE, 'build', '--bypass-lock', '--logLevel', 'warn', '--outDir', out, '--emptyOutDir'],
    { cwd: ROOT, encoding: 'utf8', env: { ...process.env, MULTIACT_PUBLIC_DIR: pub } });
  if (r.status !== 0) throw new Error(`offline.test: vite build of bundle B failed:\n${r.stdout}\n${r.stderr}`);
  return { out, id: m.id };
}

/** What the page's service worker holds: [{ cache, url }] for every cache of this origin. */
function cachedUrls(page) {
  return page.evaluate(async () => {
    const out = [];
    for (const name of await caches.keys()) {
      for (const req of await (await caches.open(name)).keys()) out.push({ cache: name, url: req.url });
    }
    return out;
  });
}

/** Waits until a service worker is active and controls the page. */
async function swControls(page) {
  await page.evaluate(async () => {
    await navigator.serviceWorker.ready;
    while (!navigator.serviceWorker.controller) await new Promise((r) => setTimeout(r, 50));
  });
}

describe('offline and updates (service worker)', { timeout: waitMs(900_000) }, () => {
  let dir, server, browser, current, bundleId, next;
  before(async () => {
    fs.mkdirSync(OUT_DIR, { recursive: true });
    dir = fs.mkdtempSync(path.join(OUT_DIR, `offline-${process.pid}-`));
    const a = (await buildOnce()).dir;
    next = buildNext(dir);
    bundleId = JSON.parse(fs.readFileSync(path.join(ROOT, 'public/models/manifest.json'), 'utf8')).id;
    current = path.join(dir, 'current');
    fs.symlinkSync(a, current);
    server = await startServer({ roots: { '/': current } });
    browser = await launchBrowser({ width: 1000, height: 720 }, { serviceWorkers: 'allow' });
  });
  after(async () => {
    await browser?.close();
    await server?.close();
    if (dir) fs.rmSync(dir, { recursive: true, force: true });
  });

  it('visited once, a three-chip link generates offline, in the page and in the embed', async () => {
    const { context } = browser;
    const page = await context.newPage();
    const errors = [];
    page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
    await page.goto(server.url + '/?demo=0', { waitUntil: 'load' }); // an empty timeline, not the first visit's demo
    await appReady(page, 60_000);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    for (const l of labels.slice(0, 3)) await dragChip(page, l);
    await waitGenerated(page, 3, 180_000);
    const hash = new URL(await page.evaluate(() => window.__multiact.shareUrl())).hash;
    const online = await page.evaluate(() => window.__multiact.frames());
    await swControls(page);

    // the precache holds the shell, the WASM build the page uses and the bundle; nothing else
    const urls = (await cachedUrls(page)).map((e) => new URL(e.url));
    const names = new Set(urls.map((u) => u.pathname.replace(/^\//, '')));
    for (const f of ['index.html', 'models/manifest.json', 'models/macvae.onnx', 'models/actor.onnx', 'models/body.bin', 'models/mannequin.bin', 'manifest.webmanifest']) {
      assert.ok(names.has(f), `the cache holds ${f}`);
    }
    assert.ok([...names].some((n) => /^assets\/ort-wasm-simd-threaded-[\w-]+\.wasm$/.test(n)), 'the cache holds the WASM build');
    assert.ok(![...names].some((n) => n.includes('asyncify')), 'the WebGPU build is left to the network');
    const sw = await (await fetch(server.url + '/sw.js')).text();
    for (const n of names) assert.ok(sw.includes(`"${n}"`), `${n} is in the precache list (nothing is cached at run time)`);

    await context.setOffline(true);
    try {
      assert.equal(await page.evaluate(async () => { try { await fetch('models/manifest.json?probe', { cache: 'no-store' }); return 'online'; } catch { return 'offline'; } }), 'offline');
      await page.goto('about:blank');
      // ?stored=0: the model itself runs offline (the cached WASM build and models), not the steps
      // the first visit kept on this device (core/stepStore)
      await page.goto(server.url + '/?stored=0' + hash, { waitUntil: 'load' });
      await hookReady(page, 'appReady');
      await waitGenerated(page, 3, 180_000);
      const st = await page.evaluate(() => window.__multiact.genStatus());
      assert.notEqual(st.kind, 'error', st.text);
      const ran = await page.evaluate(() => ({ stored: window.__multiact.app.loop.storedSteps, times: window.__multiact.app.stepTimes.slice() }));
      assert.equal(ran.stored, 0, 'with ?stored=0 a step came from the store');
      assert.ok(ran.times.length === 3 && ran.times.every((ms) => ms > 0), `offline, a step was not generated by the model (${ran.times.join('/')} ms)`);
      const offline = await page.evaluate(() => window.__multiact.frames());
      assert.equal(offline.length, online.length, 'the link gives the same number of frames offline');
      assert.ok(offline.every((v, i) => Math.abs(v - online[i]) < 1e-5), 'and the same motion (same seed, same backend)');
      assert.equal(await page.evaluate(() => self.crossOriginIsolated), true, 'the cached page keeps its isolation headers');
      await screenshot(page, 'offline-link');

      const embed = await context.newPage();
      await embed.goto(server.url + '/?embed=1' + hash, { waitUntil: 'load' });
      await hookReady(embed, 'appReady');
      await waitGenerated(embed, 3, 180_000);
      assert.ok(await embed.evaluate(() => document.body.classList.contains('embed')));
      assert.ok(await embed.evaluate(() => window.__multiact.numFrames()) > 0);
      // the embed shows the steps stored online, the same frames
      assert.equal(await embed.evaluate(() => window.__multiact.app.loop.storedSteps), 3, 'the embed did not show the stored steps offline');
      const shown = await embed.evaluate(() => window.__multiact.frames());
      assert.ok(shown.length === online.length && shown.every((v, i) => Math.abs(v - online[i]) < 1e-5), 'the embed\'s stored steps are not the online motion');
      await screenshot(embed, 'offline-embed');
      await embed.close();
    } finally {
      await context.setOffline(false);
    }
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a new bundle is picked up on the next visit and replaces the old one in the cache', async () => {
    const { context } = browser;
    const page = await context.newPage();
    await page.goto(server.url + '/', { waitUntil: 'load' });
    await hookReady(page, 'appReady');
    assert.equal(await page.evaluate(() => window.__multiact.modelId()), bundleId);
    const before = (await cachedUrls(page)).filter((e) => e.url.includes('/models/'));
    assert.ok(before.length >= 4 && before.every((e) => e.url.includes(`__WB_REVISION__=${bundleId}.`)), 'bundle A cached, revisions named by its id');

    fs.unlinkSync(current);
    fs.symlinkSync(next.out, current);
    // the next visit: served from the cache (bundle A) while the new worker installs; untouched,
    // the page reloads into bundle B when that worker takes over
    await page.goto(server.url + '/', { waitUntil: 'load' });
    await page.waitForFunction((id) => window.__multiact?.modelId?.() === id, next.id, { timeout: waitMs(180_000), polling: 250 });
    await appReady(page, 60_000);
    assert.notEqual(await page.evaluate(() => window.__multiact.genStatus().kind), 'error');
    const models = (await cachedUrls(page)).filter((e) => e.url.includes('/models/'));
    assert.ok(models.length >= 4, 'bundle B is cached');
    assert.ok(models.every((e) => e.url.includes(`__WB_REVISION__=${encodeURIComponent(next.id)}.`)),
      `only bundle B's files remain: ${models.map((e) => e.url.split('?')[1]).join(', ')}`);
    await page.close();
  });
});
