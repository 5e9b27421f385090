/// <reference lib="webworker" />
/**
 * The generator worker: loads the ONNX models with onnxruntime-web and runs model steps.
 *
 * Backend: WASM by default (multi-threaded when the page is cross-origin isolated, else one
 * thread); where WebGPU gives an adapter, both are warmed up and the faster one is kept (or the one
 * `prefer` names); with WASM alone there is no warm-up, the first request runs at once. The WASM
 * runtime starts as the worker starts, before the models arrive, except in a worker named
 * DEFERRED_WORKER_NAME, where it starts with the first `load`. Any
 * failure falls back to WASM with a note. Requests run one at a time.
 */
import wasmUrl from 'onnxruntime-web/ort-wasm-simd-threaded.wasm?url';
import asyncifyWasmUrl from 'onnxruntime-web/ort-wasm-simd-threaded.asyncify.wasm?url';
import type * as Ort from 'onnxruntime-web';
// Static: part of this worker's own chunk, so the runtime's WASM fetch starts as the worker starts
// (a dynamic import put a second script request before it). The WebGPU build stays dynamic.
import * as ortWasm from 'onnxruntime-web/wasm';
import { OrtStepRunner, verifyModelBytes, type OrtModule } from './ortRunner';
import { configureWasm, startWasmRuntime } from './startRuntime';
import { wasmThreads } from './wasmThreads';
import {
  DEFERRED_WORKER_NAME, requestProblem, toErrorData, transferables, type Backend, type LoadInfo, type ModelFile, type WorkerRequest, type WorkerResponse,
} from './protocol';

declare const self: DedicatedWorkerGlobalScope;

type OrtFull = OrtModule & Pick<typeof Ort, 'env'>;

let runner: OrtStepRunner | null = null;
const marks: [string, number][] = [['start', performance.timeOrigin + performance.now()]];
const mark = (name: string) => {
  marks.push([name, performance.timeOrigin + performance.now()]);
  performance.mark(`worker:${name}`); // also on the worker's own timeline (read by bench/firstFrame.mjs)
};
performance.mark('worker:start');
/** Steps run so far (the first few are marked on the worker's timeline). */
let steps = 0;
let queue: Promise<void> = Promise.resolve();

function post(msg: WorkerResponse): void {
  self.postMessage(msg, transferables(msg));
}

async function fetchModel(f: ModelFile, id: number): Promise<Uint8Array> {
  post({ type: 'progress', id, message: `downloading ${f.kind} model (${(f.bytes / 1e6).toFixed(1)} MB)` });
  let res: Response;
  try {
    res = await fetch(f.url);
  } catch (e) {
    throw new Error(`generator.worker: could not fetch the ${f.kind} model ${f.url}: ${(e as Error).message}`);
  }
  if (!res.ok) throw new Error(`generator.worker: the ${f.kind} model ${f.url} answered HTTP ${res.status}`);
  const bytes = new Uint8Array(await res.arrayBuffer());
  await verifyModelBytes(bytes, f.url.split('/').pop() ?? f.url, f.bytes, f.sha256);
  return bytes;
}

/** WASM threads by the app's rule (wasmThreads.js: 1 on <= 2 cores or without isolation). */
function threads(): number {
  return wasmThreads(self.crossOriginIsolated, self.navigator.hardwareConcurrency);
}

/**
 * Asked as the worker starts: the answer comes from the GPU process, which is soon busy compiling the
 * viewer's shaders (seconds with software WebGL); asked at load time it delayed the models' start.
 * Asking for an adapter creates no device.
 */
const gpuProbe = webgpuAvailable();

/**
 * The WASM runtime starts as the worker starts, while the page reads the manifest and the models
 * download (startRuntime.ts), without waiting for the WebGPU probe: WASM sessions always come from
 * this plain build, and the WebGPU build (which carries its own WASM) is imported only for a
 * WebGPU session. A worker named DEFERRED_WORKER_NAME starts it with the first load instead: on a
 * later visit that shows stored steps, its compile took the CPU the page's first draw needed.
 */
let wasmRuntimeStarted: Promise<OrtFull> | null = null;
function wasmRuntime(): Promise<OrtFull> {
  if (!wasmRuntimeStarted) {
    mark('runtime-start');
    wasmRuntimeStarted = (async () => {
      const ort = ortWasm as unknown as OrtFull;
      await startWasmRuntime(ort, { wasmUrl, threads: threads() });
      mark('runtime');
      return ort;
    })();
    wasmRuntimeStarted.catch(() => {}); // an error surfaces where load() awaits it
  }
  return wasmRuntimeStarted;
}
if (self.name !== DEFERRED_WORKER_NAME) void wasmRuntime();

async function webgpuAvailable(): Promise<boolean> {
  const gpu = (self.navigator as Navigator & { gpu?: { requestAdapter(): Promise<unknown> } }).gpu;
  if (!gpu) return false;
  try {
    return (await gpu.requestAdapter()) !== null;
  } catch {
    return false;
  }
}

/** One MACVAE step on a standing pose; returns its time (ms). Runs twice, times the second. */
async function warmup(r: OrtStepRunner, latent: number): Promise<number> {
  const prev = new Float32Array(120 * 315);
  for (let f = 0; f < 4; f++) for (let k = 0; k < 52; k++) { prev[f * 315 + 6 * k] = 1; prev[f * 315 + 6 * k + 4] = 1; }
  const batch = () => ({
    batch: 1, prev: prev.slice(), prevLen: [4], transLen: [10], currLen: [30], action: [0], style: [0],
    zP: new Float32Array(latent), zC: new Float32Array(latent),
  });
  await r.macvae(batch());
  const t0 = performance.now();
  await r.macvae(batch());
  return performance.now() - t0;
}

async function load(id: number, models: ModelFile[], prefer: 'auto' | Backend): Promise<LoadInfo> {
  const t0 = performance.now();
  const notes: string[] = [];
  mark('load');
  if (prefer !== 'webgpu') void wasmRuntime(); // (a deferred worker's runtime starts here, beside the models' download)
  const gpuP = prefer !== 'wasm' ? gpuProbe : Promise.resolve(false);
  const files = await Promise.all(models.map(async (f) => ({ f, bytes: await fetchModel(f, id) })));
  mark('fetched');
  const macvae = files.find((x) => x.f.kind === 'macvae');
  if (!macvae) throw new Error('generator.worker: load got no macvae model');
  const n = threads();
  if (n === 1 && !self.crossOriginIsolated) notes.push('one WASM thread: the page is not cross-origin isolated');
  const specs = files.map(({ f, bytes }) => ({ kind: f.kind, bytes, output: f.outputs[0] ?? 'motion' }));
  // ACTOR (the first step, once per timeline) on WASM skips onnxruntime's graph optimiser: on the
  // bundle's actor it changes the output by float rounding only (< 1e-5, tests/unit/worker/
  // ortRunner.test.ts) and not the step time, but doubled the CPU of making the session and of its
  // first run (docs/offline.md, "First frame"), all of it on the first frame's path. MACVAE keeps the full optimiser: its step repeats, for models (the
  // official one) whose step times were measured with it.
  const actorOptions = (ep: Backend) => (ep === 'wasm' ? { graphOptimizationLevel: 'disabled' as const } : undefined);
  // MACVAE's session is made by its first step (a warm-up, or the first real MACVAE step): the first
  // motion, ACTOR's, does not wait on it.
  const build = (ort: OrtModule, ep: Backend) => OrtStepRunner.create(ort, specs.map((s) => ({ ...s, bytes: s.bytes.slice(), options: s.kind === 'actor' ? actorOptions(ep) : undefined })), {
    executionProviders: [ep], graphOptimizationLevel: 'all',
  }, { defer: 'macvae' });
  const buildWasm = async () => {
    const ort = await wasmRuntime();
    mark('ort-imported');
    post({ type: 'progress', id, message: 'starting the model (WASM)' });
    const r = await build(ort, 'wasm');
    mark('sessions');
    return r;
  };
  // The WASM session starts now; the WebGPU probe's answer (which can take a while) is awaited after.
  const wasmFirst = prefer !== 'webgpu' ? buildWasm() : null;
  wasmFirst?.catch(() => {}); // awaited below
  const gpu = await gpuP;
  mark('gpu-probed');
  if (prefer === 'webgpu' && !gpu) notes.push('WebGPU was asked for but this browser gives no adapter; using WASM');
  let best: { r: OrtStepRunner; ep: Backend; ms: number } | null = null;
  const warmupMs: LoadInfo['warmupMs'] = {};
  if (wasmFirst || !gpu) {
    const r = await (wasmFirst ?? buildWasm());
    // The warm-up only serves to compare backends: with WASM the only one, the first real step
    // runs at once (it pays the same first-run cost the warm-up would have).
    let ms = NaN;
    if (gpu) { ms = warmupMs.wasm = await warmup(r, macvae.f.latent); mark('warmup'); }
    best = { r, ep: 'wasm', ms };
  }
  if (gpu) {
    post({ type: 'progress', id, message: 'trying WebGPU' });
    try {
      const ort = (await import('onnxruntime-web/webgpu')) as unknown as OrtFull;
      configureWasm(ort, { wasmUrl: asyncifyWasmUrl, threads: n });
      const r = await build(ort, 'webgpu');
      const ms = await warmup(r, macvae.f.latent);
      warmupMs.webgpu = ms;
      if (!best || ms < best.ms) {
        if (best) await best.r.release();
        best = { r, ep: 'webgpu', ms };
      } else {
        notes.push(`WebGPU step ${ms.toFixed(0)} ms was slower than WASM ${best.ms.toFixed(0)} ms; using WASM`);
        await r.release();
      }
    } catch (e) {
      notes.push(`WebGPU failed (${(e as Error).message ?? String(e)}); using WASM`);
      if (!best) {
        const r = await buildWasm();
        best = { r, ep: 'wasm', ms: await warmup(r, macvae.f.latent) };
        warmupMs.wasm = best.ms;
      }
    }
  }
  if (!best) throw new Error('generator.worker: no backend could run the model');
  if (runner) await runner.release();
  runner = best.r;
  return { backend: best.ep, threads: best.ep === 'wasm' ? n : 0, loadMs: performance.now() - t0, warmupMs, notes, marks: marks.splice(0) };
}

async function handle(req: WorkerRequest): Promise<void> {
  try {
    switch (req.type) {
      case 'load':
        post({ type: 'loaded', id: req.id, info: await load(req.id, req.models, req.prefer) });
        return;
      case 'dispose':
        if (runner) await runner.release();
        runner = null;
        post({ type: 'disposed', id: req.id });
        return;
      case 'macvae':
      case 'actor': {
        if (!runner) throw new Error(`generator.worker: ${req.type} step before the models were loaded`);
        const t0 = performance.now();
        const n = steps++;
        if (n < 3) performance.mark(`worker:step${n}-${req.type}-start`);
        const motion = req.type === 'macvae' ? await runner.macvae(req.batch) : await runner.actor(req.batch);
        if (n < 3) performance.mark(`worker:step${n}-end`);
        post({ type: 'result', id: req.id, motion, ms: performance.now() - t0 });
        return;
      }
    }
  } catch (e) {
    post({ type: 'error', id: req.id, error: toErrorData(e) });
  }
}

self.onmessage = (ev: MessageEvent<unknown>) => {
  const problem = requestProblem(ev.data);
  if (problem) {
    const id = (ev.data as { id?: unknown } | null)?.id;
    post({ type: 'error', id: Number.isInteger(id) ? (id as number) : -1, error: { name: 'ProtocolError', message: problem } });
    return;
  }
  const req = ev.data as WorkerRequest;
  queue = queue.then(() => handle(req));
};
