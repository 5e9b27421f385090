/**
 * The browser bench: onnxruntime-web in this page (served by bench/chromium.mjs with COOP/COEP,
 * so WASM threads work), WASM at the given thread counts, the app's default (WASM with
 * the app's thread count, src/worker/wasmThreads.js, served at /src/worker/), WebGPU where an adapter exists,
 * and the WASM SIMD128 peak. runBench(cfg) -> { rows, notes, env, wasm_peak, memory }.
 * cfg: { manifest, files: {"<kind>.<variant>": url}, plan: [{key, batch, threads (a number or
 *        'default')}], reps, warmup }.
 */
import { stepFeeds, timeInterleaved, timeRuns } from './step.mjs';
import { measurePeak } from '../wasm_peak/peak.mjs';
import { wasmThreads } from '/src/worker/wasmThreads.js';

async function fetchBytes(url) {
  const r = await fetch(url);
  if (!r.ok) throw new Error(`bench page: ${url} answered ${r.status}`);
  return new Uint8Array(await r.arrayBuffer());
}

async function webgpuAdapter() {
  if (!navigator.gpu) return 'navigator.gpu is absent';
  try {
    const a = await navigator.gpu.requestAdapter();
    return a ? null : 'navigator.gpu.requestAdapter() gave no adapter';
  } catch (e) {
    return `requestAdapter failed: ${e.message}`;
  }
}

async function timeOne(ort, bytes, ep, manifest, kind, batch, reps, warmup) {
  const s = await ort.InferenceSession.create(bytes, { executionProviders: [ep], graphOptimizationLevel: 'all' });
  try {
    return await timeRuns(s, stepFeeds(ort, manifest, kind, batch), { reps, warmup });
  } finally {
    await s.release();
  }
}

export async function runBench(cfg) {
  const rows = [], notes = [];
  const hw = navigator.hardwareConcurrency || 1;
  const defaultThreads = wasmThreads(self.crossOriginIsolated, navigator.hardwareConcurrency); // the app's own rule
  const env = { crossOriginIsolated: self.crossOriginIsolated, hardwareConcurrency: hw, userAgent: navigator.userAgent, defaultThreads };
  const files = {};
  for (const [k, url] of Object.entries(cfg.files)) files[k] = await fetchBytes(url);
  const ort = await import('/ort/ort.wasm.min.mjs');
  ort.env.wasm.wasmPaths = '/ort/';
  ort.env.wasm.proxy = false;
  env.ort = ort.env.versions?.web;
  const threadsOf = (item) => (item.threads === 'default' ? defaultThreads : item.threads);
  const th = Math.max(...cfg.plan.map(threadsOf)); // one page = one thread count (fixed at WASM init)
  ort.env.wasm.numThreads = th;
  const items = [];
  for (const item of cfg.plan) {
    if (th > 1 && !self.crossOriginIsolated) { notes.push(`${item.key} threads ${th}: page not cross-origin isolated`); continue; }
    const [kind, ...rest] = item.key.split('.');
    try {
      const c0 = performance.now();
      const session = await ort.InferenceSession.create(files[item.key].slice(), { executionProviders: ['wasm'], graphOptimizationLevel: 'all' });
      items.push({ item, kind, variant: rest.join('.'), create_ms: performance.now() - c0, session, feeds: stepFeeds(ort, cfg.manifest, kind, item.batch) });
    } catch (e) {
      notes.push(`wasm ${item.key} b${item.batch} t${th}: ${e.message}`);
    }
  }
  const stats = await timeInterleaved(items, { reps: cfg.reps, warmup: cfg.warmup });
  items.forEach((it, k) => rows.push({ runtime: 'ort-web-wasm-chromium', model: it.kind, variant: it.variant, batch: it.item.batch, threads: th, page_default: it.item.threads === 'default', ...stats[k], create_ms: it.create_ms }));
  for (const it of items) await it.session.release();
  const wasm_peak = { simd128_muladd: await measurePeak(), relaxed_madd: await measurePeak({ fma: true }) };
  let memory = null;
  try {
    if (performance.measureUserAgentSpecificMemory) memory = (await performance.measureUserAgentSpecificMemory()).bytes;
  } catch (e) {
    notes.push(`measureUserAgentSpecificMemory: ${e.message}`);
  }
  return { rows, notes, env, wasm_peak, memory_bytes: memory, js_heap_bytes: performance.memory?.usedJSHeapSize ?? null };
}

/** WebGPU rows (a separate page load: the webgpu build of onnxruntime-web). */
export async function runWebgpu(cfg) {
  const rows = [], notes = [];
  const why = await webgpuAdapter();
  if (why) return { rows, notes: [`WebGPU not offered: ${why}`], available: false };
  const ort = await import('/ort/ort.webgpu.min.mjs');
  ort.env.wasm.wasmPaths = '/ort/';
  for (const [key, url] of Object.entries(cfg.files)) {
    const [kind, ...rest] = key.split('.');
    const bytes = await fetchBytes(url);
    for (const batch of cfg.batches) {
      try {
        const r = await timeOne(ort, bytes.slice(), 'webgpu', cfg.manifest, kind, batch, cfg.reps, cfg.warmup);
        rows.push({ runtime: 'ort-web-webgpu-chromium', model: kind, variant: rest.join('.'), batch, threads: 0, ...r });
      } catch (e) {
        notes.push(`webgpu ${key} b${batch}: ${e.message}`);
      }
    }
  }
  return { rows, notes, available: true };
}
