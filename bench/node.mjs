/**
 * Node runtimes: onnxruntime-web WASM and onnxruntime-node native (CPU EP).
 *
 * onnxruntime-web fixes its WASM thread count when its module first initialises, so each web
 * thread count runs in a process of its own:
 *   node bench/node.mjs --runtime web|native --threads N --job job.json   (prints JSON to stdout)
 * job.json: { manifest, files: {"<kind>.<variant>": path}, batches, reps, warmup, model?, lengths? }
 *   (model: the rows' model name, default the kind; lengths: the step, default the app's).
 * Output: { rows: [{runtime, model, variant, batch, threads, median_ms, min_ms, max_ms, reps}],
 *           notes, versions, max_rss_bytes }.
 */
import fs from 'node:fs';
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { stepFeeds, stepName, timeInterleaved } from './page/step.mjs';

async function benchProcess(runtime, threads, job) {
  const rows = [], notes = [];
  let ort, options, name;
  if (runtime === 'web') {
    ort = await import('onnxruntime-web');
    ort.env.wasm.numThreads = threads;
    options = { executionProviders: ['wasm'], graphOptimizationLevel: 'all' };
    name = 'ort-web-wasm-node';
  } else {
    ort = await import('onnxruntime-node');
    options = { executionProviders: ['cpu'], graphOptimizationLevel: 'all', intraOpNumThreads: threads, interOpNumThreads: 1 };
    name = 'ort-node-native';
  }
  const items = [];
  for (const [key, file] of Object.entries(job.files)) {
    const [kind, ...rest] = key.split('.');
    const bytes = new Uint8Array(fs.readFileSync(file));
    for (const batch of job.batches) {
      try {
        const c0 = performance.now();
        const session = await ort.InferenceSession.create(bytes, options);
        items.push({ key, kind, variant: rest.join('.'), batch, create_ms: performance.now() - c0, session, feeds: stepFeeds(ort, job.manifest, kind, batch, 1, job.lengths ?? null) });
      } catch (e) {
        notes.push(`${name} ${key} b${batch} t${threads}: ${e.message}`);
      }
    }
  }
  const stats = await timeInterleaved(items, { reps: job.reps, warmup: job.warmup });
  items.forEach((it, k) => rows.push({ runtime: name, model: job.model ?? it.kind, ...(job.lengths ? { step: stepName(job.lengths) } : {}), variant: it.variant, batch: it.batch, threads, ...stats[k], create_ms: it.create_ms }));
  for (const it of items) await it.session.release();
  const versions = { node: process.version, [runtime === 'web' ? 'onnxruntime-web' : 'onnxruntime-node']: ort.env?.versions?.[runtime === 'web' ? 'web' : 'node'] ?? null };
  return { rows, notes, versions, max_rss_bytes: process.resourceUsage().maxRSS * 1024 };
}

/** Runs one child process per (runtime, threads); returns merged {rows, notes, versions, max_rss_bytes}. */
export function benchNode(job, plan, jobPath, log = () => {}) {
  fs.writeFileSync(jobPath, JSON.stringify(job));
  const out = { rows: [], notes: [], versions: {}, max_rss_bytes: {} };
  for (const { runtime, threads } of plan) {
    log(`node ${runtime} threads ${threads} ...`);
    const r = spawnSync(process.execPath, [fileURLToPath(import.meta.url), '--runtime', runtime, '--threads', String(threads), '--job', jobPath],
      { encoding: 'utf8', maxBuffer: 64 << 20, timeout: 30 * 60e3 });
    if (r.status !== 0) {
      out.notes.push(`node ${runtime} t${threads} failed: ${(r.stderr || r.error?.message || '').slice(-400)}`);
      continue;
    }
    const res = JSON.parse(r.stdout.trim().split('\n').pop());
    out.rows.push(...res.rows);
    out.notes.push(...res.notes);
    Object.assign(out.versions, res.versions);
    out.max_rss_bytes[`${runtime}-t${threads}`] = res.max_rss_bytes;
  }
  return out;
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const arg = (k) => process.argv[process.argv.indexOf(k) + 1];
  const job = JSON.parse(fs.readFileSync(arg('--job'), 'utf8'));
  const res = await benchProcess(arg('--runtime'), Number(arg('--threads')), job);
  process.stdout.write(JSON.stringify(res) + '\n');
  process.exit(0);
}
