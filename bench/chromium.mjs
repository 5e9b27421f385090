/**
 * Headless Chromium runs: a static server of our own (COOP/COEP headers, so the bench page is
 * cross-origin isolated and WASM threads work) serves bench/page/, onnxruntime-web's dist/, the
 * model files and, for the first-frame measurement, the built app (dist/).
 *
 *   startServer({ roots }) -> { url, close }      roots: { '/prefix/': dir }  (longest prefix wins)
 *   withBrowser(fn)                                launches /usr/bin/chromium (fresh profile), fn(browser)
 *   benchChromium(...)                             WASM rows per thread count (a fresh page each, as
 *                                                  onnxruntime-web fixes its threads at init), WebGPU
 *                                                  where offered, WASM SIMD peak, memory.
 *   benchWebgpu(...)                               WebGPU rows alone (e.g. with SWIFTSHADER_WEBGPU_ARGS).
 */
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/e2e/harness.mjs';

const TYPES = {
  '.html': 'text/html; charset=utf-8', '.js': 'text/javascript', '.mjs': 'text/javascript', '.css': 'text/css',
  '.json': 'application/json', '.wasm': 'application/wasm', '.onnx': 'application/octet-stream',
  '.bin': 'application/octet-stream', '.svg': 'image/svg+xml', '.png': 'image/png', '.map': 'application/json',
};

export function startServer({ roots, isolate = true }) {
  const prefixes = Object.keys(roots).sort((a, b) => b.length - a.length);
  const server = http.createServer((req, res) => {
    const u = new URL(req.url, 'http://x');
    const pre = prefixes.find((p) => u.pathname.startsWith(p));
    const headers = { 'Cache-Control': 'no-store', 'Cross-Origin-Resource-Policy': 'same-origin' };
    if (isolate) Object.assign(headers, { 'Cross-Origin-Opener-Policy': 'same-origin', 'Cross-Origin-Embedder-Policy': 'require-corp' });
    if (!pre) { res.writeHead(404, headers); res.end('not found'); return; }
    const base = path.resolve(roots[pre]);
    let file = path.resolve(base, decodeURIComponent(u.pathname.slice(pre.length)) || 'index.html');
    if (!file.startsWith(base)) { res.writeHead(403, headers); res.end(); return; }
    if (fs.existsSync(file) && fs.statSync(file).isDirectory()) file = path.join(file, 'index.html');
    fs.readFile(file, (err, data) => {
      if (err) { res.writeHead(404, headers); res.end('not found'); return; }
      res.writeHead(200, { ...headers, 'Content-Type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
      res.end(data);
    });
  });
  return new Promise((resolve) => server.listen(0, '127.0.0.1', () => {
    resolve({ url: `http://127.0.0.1:${server.address().port}`, close: () => new Promise((r) => server.close(r)) });
  }));
}

/** Launches /usr/bin/chromium headless (playwright gives it a fresh temporary --user-data-dir). */
export async function withBrowser(fn, { extraArgs = [] } = {}) {
  const { chromium } = await import('playwright-core');
  const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: [...CHROMIUM_ARGS, ...extraArgs] });
  try {
    return await fn(browser);
  } finally {
    await browser.close();
  }
}

async function openBench(browser, url) {
  const page = await (await browser.newContext()).newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  await page.goto(`${url}/bench/page/index.html`);
  try {
    await page.waitForFunction(() => window.benchReady === true, null, { timeout: 60e3 });
  } catch (e) {
    await page.context().close();
    throw new Error(`bench page did not start: ${errors.join('; ') || e.message}`);
  }
  return page;
}

/**
 * cfg: { url (server with /bench/, /ort/, /files/ roots), manifest, files {"<kind>.<variant>": url},
 *        plans: [[{key, batch, threads}]...] one page per plan, reps, warmup, model?, lengths? }
 *   (model, lengths: as bench/page/bench.mjs).
 */
export async function benchChromium(browser, cfg, log = () => {}) {
  const out = { rows: [], notes: [], env: null, wasm_peak: null, memory_bytes: null, webgpu: null };
  for (const plan of cfg.plans) {
    log(`chromium plan: ${plan.map((p) => `${p.key}/b${p.batch}/t${p.threads}`).join(' ')}`);
    const page = await openBench(browser, cfg.url);
    try {
      const res = await page.evaluate((c) => window.runBench(c), { manifest: cfg.manifest, files: cfg.files, plan, reps: cfg.reps, warmup: cfg.warmup, model: cfg.model, lengths: cfg.lengths });
      out.rows.push(...res.rows);
      out.notes.push(...res.notes);
      out.env = res.env;
      out.wasm_peak = res.wasm_peak;
      out.memory_bytes = Math.max(out.memory_bytes ?? 0, res.memory_bytes ?? 0) || null;
    } catch (e) {
      out.notes.push(`chromium plan failed: ${e.message.slice(0, 400)}`);
    } finally {
      await page.context().close();
    }
  }
  out.webgpu = await benchWebgpu(browser, { ...cfg, batches: [1, 4] }, 'ort-web-webgpu-chromium');
  out.rows.push(...out.webgpu.rows);
  return out;
}

/** WebGPU rows on the files named by cfg.webgpuKeys, or { available: false, notes } where no adapter. */
export async function benchWebgpu(browser, cfg, runtime) {
  const page = await openBench(browser, cfg.url);
  try {
    const files = Object.fromEntries(Object.entries(cfg.files).filter(([k]) => cfg.webgpuKeys.includes(k)));
    const res = await page.evaluate((c) => window.runWebgpu(c), { manifest: cfg.manifest, files, batches: cfg.batches, reps: cfg.reps, warmup: cfg.warmup, model: cfg.model, lengths: cfg.lengths, checkVsWasm: cfg.checkVsWasm });
    res.rows = res.rows.map((r) => ({ ...r, runtime }));
    return res;
  } catch (e) {
    return { available: false, notes: [`WebGPU run failed: ${e.message.slice(0, 300)}`], rows: [] };
  } finally {
    await page.context().close();
  }
}

/** Flags that give headless Chromium a software (SwiftShader) WebGPU adapter: a correctness and
 *  CPU-emulation check of the WebGPU path, not a user's GPU speed. */
export const SWIFTSHADER_WEBGPU_ARGS = ['--enable-unsafe-webgpu', '--use-webgpu-adapter=swiftshader', '--enable-features=Vulkan'];
