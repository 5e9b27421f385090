/**
 * The browser bench: onnxruntime-web in this page (served by bench/chromium.mjs with COOP/COEP,
 * so WASM threads work), WASM at the given thread counts, the app's default (WASM with
 * the app's thread count, src/worker/wasmThreads.js, served at /src/worker/), WebGPU where an adapter exists,
 * and the WASM SIMD128 peak. runBench(cfg) -> { rows, notes, env, wasm_peak, memory }.
 * cfg: { manifest, files: {"<kind>.<variant>": url}, plan: [{key, batch, threads (a number or
 *        'default')}], reps, warmup, model? (the rows' model name, default the kind), lengths?
 *        ({prev_len, trans_len, curr_len}: the step, default the app's; rows then carry `step`) }.
 */
import { stepFeeds, stepName, timeInterleaved, timeRuns } from './step.mjs';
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

async function timeOne(ort, bytes, ep, manifest, kind, batch, reps, warmup, lengths = null) {
  const s = await ort.InferenceSession.create(bytes, { executionProviders: [ep], graphOptimizationLevel: 'all' });
  try {
    return await timeRuns(s, stepFeeds(ort, manifest, kind, batch, 1, lengths), { reps, warmup });
  } finally {
    await s.release();
  }
}

/** The fields a row gets from cfg: its model name and, for a given step, the step's lengths. */
function rowTags(cfg, kind) {
  return { model: cfg.model ?? kind, ...(cfg.lengths ? { step: stepName(cfg.lengths) } : {}) };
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
      items.push({ item, kind, variant: rest.join('.'), create_ms: performance.now() - c0, session, feeds: stepFeeds(ort, cfg.manifest, kind, item.batch, 1, cfg.lengths) });
    } catch (e) {
      notes.push(`wasm ${item.key} b${item.batch} t${th}: ${e.message}`);
    }
  }
  const stats = await timeInterleaved(items, { reps: cfg.reps, warmup: cfg.warmup });
  items.forEach((it, k) => rows.push({ runtime: 'ort-web-wasm-chromium', ...rowTags(cfg, it.kind), variant: it.variant, batch: it.item.batch, threads: th, page_default: it.item.threads === 'default', ...stats[k], create_ms: it.create_ms }));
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

/** max |webgpu - wasm| of one step's output on the same feeds (a functional check of WebGPU). */
async function webgpuVsWasm(ort, bytes, manifest, kind, batch, lengths) {
  const feeds = stepFeeds(ort, manifest, kind, batch, 1, lengths);
  const out = {};
  for (const ep of ['webgpu', 'wasm']) {
    const s = await ort.InferenceSession.create(bytes.slice(), { executionProviders: [ep], graphOptimizationLevel: 'all' });
    try {
      const r = await s.run(feeds);
      out[ep] = r[s.outputNames[0]].data;
    } finally {
      await s.release();
    }
  }
  let m = 0;
  for (let i = 0; i < out.wasm.length; i++) m = Math.max(m, Math.abs(out.webgpu[i] - out.wasm[i]));
  return m;
}

/** WebGPU rows (a separate page load: the webgpu build of onnxruntime-web); cfg.checkVsWasm adds
 *  each row's max_abs_diff_vs_wasm. */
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
        const r = await timeOne(ort, bytes.slice(), 'webgpu', cfg.manifest, kind, batch, cfg.reps, cfg.warmup, cfg.lengths);
        const check = cfg.checkVsWasm ? { max_abs_diff_vs_wasm: await webgpuVsWasm(ort, bytes, cfg.manifest, kind, batch, cfg.lengths) } : {};
        rows.push({ runtime: 'ort-web-webgpu-chromium', ...rowTags(cfg, kind), variant: rest.join('.'), batch, threads: 0, ...r, ...check });
      } catch (e) {
        notes.push(`webgpu ${key} b${batch}: ${e.message}`);
      }
    }
  }
  return { rows, notes, available: true };
}
