/**
 * End-to-end harness (node:test + playwright-core + headless /usr/bin/chromium) against the BUILT page.
 *
 *   import { startApp } from './harness.mjs';
 *   const app = await startApp();            // vite build (once per process, private folder), vite preview, browser
 *   const { page, errors } = await app.open('?seed=1');
 *   ...; await app.screenshot(page, 'name'); // tests/e2e/out/name.png
 *   await app.close();                       // browser and server stopped
 *
 * Also: decodePng(buffer) -> {width, height, data (RGBA)}, diffPixels(a, b, rect, tol), dropFile(page, selector, bytes, name).
 */
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';
import { chromium } from 'playwright-core';

export const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const OUT_DIR = path.join(ROOT, 'tests/e2e/out');
const VITE = path.join(ROOT, 'node_modules/vite/bin/vite.js');
export const CHROMIUM = process.env.CHROMIUM_PATH || '/usr/bin/chromium';
/**
 * Waits scaled for a loaded machine: `E2E_TIMEOUT_SCALE=4 node --test ...` multiplies every wait of
 * the harness and of the files that use it (default 1). A timeout is no assertion here (speed is
 * the bench's business), only how long a test waits before it gives up.
 */
export const timeoutScale = Math.max(1, Number(process.env.E2E_TIMEOUT_SCALE) || 1);
export const waitMs = (ms) => ms * timeoutScale;

export const CHROMIUM_ARGS = [
  '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update',
  '--disable-sync', '--no-first-run', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
];
let built = null;

/**
 * `vite build` of the working tree into a private folder for this process (tests/e2e/out/dist-<pid>),
 * once per process. Private, so concurrent test runs (other files, other people) never rebuild the
 * bundle another run is serving; `--bypass-lock` because those runs are expected.
 */
export function buildOnce() {
  if (!built) {
    built = (async () => {
      const dir = path.join(OUT_DIR, `dist-${process.pid}`);
      fs.mkdirSync(OUT_DIR, { recursive: true });
      const t0 = Date.now();
      const r = spawnSync(process.execPath, [VITE, 'build', '--bypass-lock', '--logLevel', 'warn', '--outDir', dir, '--emptyOutDir'], { cwd: ROOT, encoding: 'utf8' });
      if (r.status !== 0) throw new Error(`harness.buildOnce: vite build failed (exit ${r.status}):\n${r.stdout}\n${r.stderr}`);
      process.once('exit', () => fs.rmSync(dir, { recursive: true, force: true }));
      return { dir, ms: Date.now() - t0 };
    })();
  }
  return built;
}

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
  });
}

/** `vite preview` of a built folder (default: this process's build) on a free localhost port; resolves once it answers. */
export async function startServer(dir) {
  const outDir = dir ?? (await buildOnce()).dir;
  const port = await freePort();
  const child = spawn(process.execPath, [VITE, 'preview', '--bypass-lock', '--outDir', outDir, '--host', '127.0.0.1', '--port', String(port), '--strictPort'], {
    cwd: ROOT, stdio: ['ignore', 'pipe', 'pipe'],
  });
  // If this test process dies without stop(), take the server down with it.
  const reap = () => { if (child.exitCode === null) child.kill('SIGKILL'); };
  process.once('exit', reap);
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  const url = `http://127.0.0.1:${port}/`;
  const t0 = Date.now();
  for (;;) {
    if (child.exitCode !== null) throw new Error(`harness.startServer: vite preview exited (${child.exitCode}):\n${log}`);
    try { const r = await fetch(url); if (r.ok) break; } catch { /* not up yet */ }
    if (Date.now() - t0 > 30_000) { child.kill(); throw new Error(`harness.startServer: no answer from ${url} in 30 s:\n${log}`); }
    await new Promise((r) => setTimeout(r, 150));
  }
  return {
    url,
    log: () => log,
    stop: () => new Promise((resolve) => {
      process.off('exit', reap);
      if (child.exitCode !== null) return resolve();
      child.once('exit', () => resolve());
      child.kill('SIGTERM');
      setTimeout(() => { if (child.exitCode === null) child.kill('SIGKILL'); }, 3000).unref();
    }),
  };
}

/**
 * Headless Chromium with a fresh profile directory (removed by close()). Service workers are
 * blocked unless `serviceWorkers: 'allow'`: the page's worker (src/serviceWorker.ts) serves later
 * pages from its cache, where page.route() cannot see their requests; tests/e2e/offline.test.mjs
 * is the one that allows it. `touch: true` emulates a phone: touch events, `pointer: coarse`, a
 * mobile viewport (no hover, no mouse).
 */
export async function launchBrowser(viewport = { width: 1000, height: 720 }, { serviceWorkers = 'block', touch = false } = {}) {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'multiact-e2e-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS, viewport, deviceScaleFactor: 1, serviceWorkers,
    ...(touch ? { hasTouch: true, isMobile: true } : {}),
  });
  if (timeoutScale > 1) context.setDefaultTimeout(waitMs(30_000)); // playwright's own waits (drags, clicks)
  return {
    context,
    close: async () => { await context.close(); fs.rmSync(userDataDir, { recursive: true, force: true }); },
  };
}

/**
 * Waits for the page's debug hook (window.__multiact appears once main.ts has run, which boot.ts
 * loads as its own chunk, so after the load event), then for its `what` promise (ready, appReady).
 */
export async function hookReady(page, what = 'ready') {
  // 180 s (x E2E_TIMEOUT_SCALE): on the shared 2-core machine (load 15 to 30) a page load took up to 160 s
  // (measured); the first page of a fresh browser blocked its main thread for 65 s before the hook appeared
  // (software WebGL, ReadPixels stall)
  await page.waitForFunction(() => window.__multiact !== undefined, null, { timeout: waitMs(180_000) });
  await page.evaluate((k) => window.__multiact[k], what);
}

/**
 * Build, serve, launch. `open(query)` loads the page, collects console errors and page errors into
 * `errors`, and waits for `window.__multiact.ready`.
 */
export async function startApp(opts = {}) {
  const server = await startServer();
  let browser;
  try { browser = await launchBrowser(opts.viewport, { touch: opts.touch }); } catch (e) { await server.stop(); throw e; }
  const pages = [];
  return {
    url: server.url,
    /** A new page of the test browser (e.g. to add init scripts before open(query, { page })). */
    async newPage() {
      const page = await browser.context.newPage();
      pages.push(page);
      return page;
    },
    async open(query = '', { waitReady = true, page: given = null } = {}) {
      const page = given ?? await this.newPage();
      const errors = [];
      page.on('console', (m) => { if (m.type() === 'error') errors.push(`console.error: ${m.text()}`); });
      // (the message alone is what tests compare; the stack goes to stderr, to find where it came from)
      page.on('pageerror', (e) => { errors.push(`pageerror: ${e.message}`); console.error(`[pageerror] ${e.stack ?? e.message}`); });
      page.on('requestfailed', (r) => errors.push(`requestfailed: ${r.url()} ${r.failure()?.errorText}`));
      await page.goto(server.url + query, { waitUntil: 'load' });
      if (waitReady) await hookReady(page);
      return { page, errors };
    },
    screenshot: (page, name, o = {}) => screenshot(page, name, o),
    async close() {
      for (const p of pages) await p.close().catch(() => {});
      await browser.close();
      await server.stop();
    },
  };
}

/** Screenshot of the page (or `o.selector`) to tests/e2e/out/<name>.png; returns the PNG buffer. */
export async function screenshot(page, name, o = {}) {
  fs.mkdirSync(OUT_DIR, { recursive: true });
  const file = path.join(OUT_DIR, `${name}.png`);
  const target = o.selector ? page.locator(o.selector) : page;
  return target.screenshot({ path: file, animations: 'allow' });
}

/** Wait `n` animation frames in the page (the render loop has run at least that often). */
export function frames(page, n = 2) {
  return page.evaluate((k) => new Promise((res) => { let i = 0; const f = () => (++i >= k ? res() : requestAnimationFrame(f)); requestAnimationFrame(f); }), n);
}

/**
 * Wait until the viewer has drawn a frame after draw count `after` (window.__multiact.viewer.drawCount;
 * null: asks for a draw of the page as it is now and waits for it),
 * then two more display frames so that it is composited. Returns the draw count it saw. A plain
 * frames(page, n) is not enough: the page holds its first draw until the generator starts (at most
 * 1 s, viewer.holdDrawing), and under load that outlasted 3 display frames (a screenshot then showed no body).
 */
export async function drawnAfter(page, after = null) {
  if (after === null) { // a draw of the page as it is now
    after = await page.evaluate(() => { window.__multiact.viewer.requestRender(); return window.__multiact.viewer.drawCount; });
  }
  await page.waitForFunction((n) => window.__multiact.viewer.drawCount > n, after, { timeout: waitMs(60_000) });
  await frames(page, 2);
  return page.evaluate(() => window.__multiact.viewer.drawCount);
}

/** Dispatch a real drop event carrying `bytes` as a File named `name` onto `selector`. */
export async function dropFile(page, selector, bytes, name) {
  const b64 = Buffer.from(bytes).toString('base64');
  await page.evaluate(({ selector, b64, name }) => {
    const bin = atob(b64);
    const data = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) data[i] = bin.charCodeAt(i);
    const dt = new DataTransfer();
    dt.items.add(new File([data], name, { type: 'application/octet-stream' }));
    const target = document.querySelector(selector);
    if (!target) throw new Error(`dropFile: no element ${selector}`);
    for (const type of ['dragenter', 'dragover', 'drop']) {
      target.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }
  }, { selector, b64, name });
}

/** Minimal PNG decoder (8-bit RGB/RGBA, non-interlaced: what Chromium screenshots are). */
export function decodePng(buf) {
  const sig = [137, 80, 78, 71, 13, 10, 26, 10];
  for (let i = 0; i < 8; i++) if (buf[i] !== sig[i]) throw new Error('decodePng: not a PNG');
  let off = 8, width = 0, height = 0, bitDepth = 0, colorType = 0, interlace = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off); const type = buf.toString('ascii', off + 4, off + 8);
    const body = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4); bitDepth = body[8]; colorType = body[9]; interlace = body[12];
    } else if (type === 'IDAT') idat.push(body);
    else if (type === 'IEND') break;
    off += 12 + len;
  }
  const channels = { 2: 3, 6: 4 }[colorType];
  if (bitDepth !== 8 || !channels || interlace !== 0) {
    throw new Error(`decodePng: unsupported PNG (bit depth ${bitDepth}, colour type ${colorType}, interlace ${interlace})`);
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? px[y * stride + x - channels] : 0;
      const b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? px[(y - 1) * stride + x - channels] : 0;
      let v = line[x];
      if (f === 1) v += a; else if (f === 2) v += b; else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) { const p = a + b - c; const pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c); v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = v & 255;
    }
  }
  const data = new Uint8Array(width * height * 4);
  for (let i = 0; i < width * height; i++) {
    data[4 * i] = px[channels * i]; data[4 * i + 1] = px[channels * i + 1]; data[4 * i + 2] = px[channels * i + 2];
    data[4 * i + 3] = channels === 4 ? px[channels * i + 3] : 255;
  }
  return { width, height, data };
}

/**
 * Pixels inside `rect` ({x, y, width, height}, image px; default whole image) whose colour differs
 * by more than `tol` (max channel difference) between two decoded images of equal size.
 */
export function diffPixels(a, b, rect = null, tol = 24) {
  if (a.width !== b.width || a.height !== b.height) throw new Error(`diffPixels: sizes differ ${a.width}x${a.height} vs ${b.width}x${b.height}`);
  const x0 = Math.max(0, Math.floor(rect?.x ?? 0)), y0 = Math.max(0, Math.floor(rect?.y ?? 0));
  const x1 = Math.min(a.width, Math.ceil(rect ? rect.x + rect.width : a.width)), y1 = Math.min(a.height, Math.ceil(rect ? rect.y + rect.height : a.height));
  let n = 0;
  for (let y = y0; y < y1; y++) for (let x = x0; x < x1; x++) {
    const i = 4 * (y * a.width + x);
    if (Math.max(Math.abs(a.data[i] - b.data[i]), Math.abs(a.data[i + 1] - b.data[i + 1]), Math.abs(a.data[i + 2] - b.data[i + 2])) > tol) n++;
  }
  return { changed: n, total: Math.max(0, x1 - x0) * Math.max(0, y1 - y0) };
}

/** The core's joint-position and finishing code for Node scripts (bench/cpu/finishCpu.ts, built by
 * vite as an SSR module into node_modules/.cache/<cacheName>), with the bundled body's bytes. */
export async function loadFinishCpu(cacheName) {
  const { build } = await import('vite');
  const outDir = path.join(ROOT, 'node_modules/.cache', cacheName);
  await build({ configFile: false, publicDir: false, logLevel: 'warn', root: ROOT,
    build: { ssr: path.join(ROOT, 'bench/cpu/finishCpu.ts'), outDir, emptyOutDir: true } });
  const mod = await import(path.join(outDir, 'finishCpu.js'));
  const bodyBytes = new Uint8Array(fs.readFileSync(path.join(ROOT, 'public/models/body.bin')));
  return { mod, bodyBytes };
}
