/**
 * The official-size model's step (d 512, 4 heads, 8 + 8 layers, FF 2048) on a SYNTHETIC checkpoint in
 * the official layout (random weights: the real last.pkl cannot ship), converted by the official
 * converter in its fast form (the default) and its plain form, with the fp16-weight and int8
 * variants of the fast one:
 *   native      onnxruntime Python, 1 thread            (python -m export official bench)
 *   WASM, Node  onnxruntime-web in Node, 1 thread       (bench/node.mjs)
 *   WASM, page  onnxruntime-web in headless Chromium, 1 thread (bench/page/)
 *   WebGPU      where Chromium offers an adapter; SwiftShader's with its flags (a functional check)
 * at two steps, prev/trans/curr 17/9/17 and 60/10/50, batch 1. Rows: model "official", variant
 * (fast | plain | fast.fp16w | fast.int8), step.
 *
 *   node bench/official.mjs [--reps 7] [--warmup 2] [--skip python,node,chromium,webgpu-swiftshader]
 *       merges its rows and `official` into reports/bench.json (npm run bench runs it too).
 *
 * The checkpoint and the converted folders are built once into export/.cache/bench/official/
 * (about 5 minutes here: a 320 MB last.pkl, two conversions with their parity checks).
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { benchNode } from './node.mjs';
import { SWIFTSHADER_WEBGPU_ARGS, benchChromium, benchWebgpu, startServer, withBrowser } from './chromium.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
export const OFFICIAL_DIR = path.join(ROOT, 'export/.cache/bench/official');
export const STEPS = [{ prev_len: 17, trans_len: 9, curr_len: 17 }, { prev_len: 60, trans_len: 10, curr_len: 50 }];

function python(args, log, timeoutMin = 20) {
  log(`python -m export ${args.join(' ')}`);
  const r = spawnSync('python', ['-m', 'export', ...args], { cwd: ROOT, encoding: 'utf8', timeout: timeoutMin * 60e3, maxBuffer: 256 << 20 });
  if (r.status !== 0) throw new Error(`official bench: python -m export ${args.slice(0, 2).join(' ')} failed: ${(r.stderr || r.error?.message || '').slice(-600)}`);
  return r.stdout;
}

/** Builds what is missing under OFFICIAL_DIR; returns { manifest, files {"macvae.<variant>": path}, variants }. */
export function prepareOfficial(log = () => {}) {
  const d = (...p) => path.join(OFFICIAL_DIR, ...p);
  if (!fs.existsSync(d('src/last.pkl'))) python(['official', 'synthetic', '--out', d('src')], log);
  for (const form of ['fast', 'plain']) {
    if (!fs.existsSync(d(form, 'manifest.json'))) {
      python(['official', 'convert', '--ckpt', d('src/last.pkl'), '--release', d('src/release'), '--out', d(form), '--form', form], log);
    }
  }
  if (!fs.existsSync(d('variants.json'))) {
    python(['official', 'variants', '--model', d('fast/macvae.onnx'), '--out-dir', d('variants'), '--json', d('variants.json')], log);
  }
  const variants = JSON.parse(fs.readFileSync(d('variants.json'), 'utf8'));
  const files = { 'macvae.fast': d('fast/macvae.onnx'), 'macvae.plain': d('plain/macvae.onnx') };
  for (const v of Object.keys(variants)) files[`macvae.fast.${v}`] = variants[v].file.startsWith('/') ? variants[v].file : path.join(ROOT, variants[v].file);
  const manifest = JSON.parse(fs.readFileSync(d('fast/manifest.json'), 'utf8'));
  const plainManifest = JSON.parse(fs.readFileSync(d('plain/manifest.json'), 'utf8'));
  const parityOf = (m) => m.models[0].config?.parity ?? m.models[0].parity ?? null;
  return { manifest, files, variants, parity: { fast: parityOf(manifest), plain: parityOf(plainManifest) } };
}

const stepName = (L) => `${L.prev_len}/${L.trans_len}/${L.curr_len}`;

/** All official rows and facts: { rows, notes, official }. */
export async function benchOfficial({ reps = 7, warmup = 2, skip = new Set(), log = () => {} } = {}) {
  const { manifest, files, variants, parity } = prepareOfficial(log);
  const rows = [], notes = [];
  const official = {
    source: 'synthetic official-layout checkpoint (python -m export official synthetic, random weights), converted by python -m export official convert',
    config: manifest.models[0].config?.official ?? null,
    steps: STEPS.map(stepName), bytes: Object.fromEntries(Object.entries(files).map(([k, p]) => [k.replace(/^macvae\./, ''), fs.statSync(p).size])),
    parity_vs_replica: parity,
    deviation_from_fp32: Object.fromEntries(Object.entries(variants).map(([v, e]) => [`fast.${v}`, e.deviation_from_fp32])),
    loadavg_start: os.loadavg(),
  };
  const variantOf = (key) => key.replace(/^macvae\./, '');
  if (!skip.has('python')) {
    const tmp = path.join(os.tmpdir(), `official-bench-${process.pid}.json`);
    try {
      python(['official', 'bench', ...Object.entries(files).flatMap(([k, p]) => ['--file', `${variantOf(k)}=${p}`]),
        '--steps', STEPS.map(stepName).join(','), '--threads', '1', '--reps', String(Math.max(reps, 10)), '--warmup', String(warmup), '--json', tmp], log, 30);
      rows.push(...JSON.parse(fs.readFileSync(tmp, 'utf8')));
    } catch (e) {
      notes.push(e.message.slice(0, 400));
    } finally {
      fs.rmSync(tmp, { force: true });
    }
  }
  if (!skip.has('node')) {
    const jobPath = path.join(os.tmpdir(), `official-job-${process.pid}.json`);
    for (const lengths of STEPS) {
      const res = benchNode({ manifest, files, batches: [1], reps, warmup, model: 'official', lengths },
        [{ runtime: 'web', threads: 1 }, { runtime: 'native', threads: 1 }], jobPath, log);
      rows.push(...res.rows);
      notes.push(...res.notes);
    }
    fs.rmSync(jobPath, { force: true });
  }
  const roots = { '/bench/': path.join(ROOT, 'bench'), '/ort/': path.join(ROOT, 'node_modules/onnxruntime-web/dist'), '/official/': OFFICIAL_DIR, '/src/worker/': path.join(ROOT, 'src/worker') };
  const urls = Object.fromEntries(Object.entries(files).map(([k, p]) => [k, '/official/' + path.relative(OFFICIAL_DIR, p)]));
  if (!skip.has('chromium')) {
    await withBrowser(async (browser) => {
      const server = await startServer({ roots });
      try {
        for (const lengths of STEPS) {
          log(`chromium official ${stepName(lengths)} ...`);
          const res = await benchChromium(browser, {
            url: server.url, manifest, files: urls, reps, warmup, webgpuKeys: ['macvae.fast'], model: 'official', lengths,
            plans: [Object.keys(files).map((key) => ({ key, batch: 1, threads: 1 }))],
          }, log);
          rows.push(...res.rows);
          notes.push(...res.notes, ...(res.webgpu?.notes ?? []));
          official.chromium_env = res.env;
          official.webgpu_available = res.webgpu?.available ?? false;
        }
      } finally {
        await server.close();
      }
    });
  }
  if (!skip.has('webgpu-swiftshader')) {
    await withBrowser(async (browser) => {
      const server = await startServer({ roots });
      try {
        log('chromium official on SwiftShader WebGPU (a functional check) ...');
        const res = await benchWebgpu(browser, {
          url: server.url, manifest, files: urls, webgpuKeys: ['macvae.fast'], batches: [1], reps: 2, warmup: 1,
          model: 'official', lengths: STEPS[0], checkVsWasm: true,
        }, 'ort-web-webgpu-swiftshader');
        rows.push(...res.rows);
        notes.push(...(res.notes ?? []).map((n) => `SwiftShader WebGPU: ${n}`));
        official.webgpu_swiftshader = { available: res.available, flags: SWIFTSHADER_WEBGPU_ARGS, max_abs_diff_vs_wasm: res.rows.map((r) => r.max_abs_diff_vs_wasm ?? null) };
      } finally {
        await server.close();
      }
    }, { extraArgs: SWIFTSHADER_WEBGPU_ARGS });
  }
  official.loadavg_end = os.loadavg();
  return { rows, notes, official };
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const argv = process.argv.slice(2);
  const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
  const log = (m) => process.stderr.write(`[bench official] ${m}\n`);
  const res = await benchOfficial({ reps: Number(opt('--reps', 7)), warmup: Number(opt('--warmup', 2)), skip: new Set(opt('--skip', '').split(',').filter(Boolean)), log });
  const reportPath = path.resolve(ROOT, opt('--report', 'reports/bench.json'));
  const report = fs.existsSync(reportPath) ? JSON.parse(fs.readFileSync(reportPath, 'utf8')) : {};
  // a partial run (--skip) replaces only the official rows of the runtimes it measured
  const fresh = new Set(res.rows.map((r) => r.runtime));
  report.rows = [...(report.rows ?? []).filter((r) => r.model !== 'official' || !fresh.has(r.runtime)), ...res.rows];
  // its notes replace the official ones only after a full run: a partial run keeps what the skipped
  // runtimes said (e.g. the WebGPU line) and says which rows it measured, when, under what load
  const skipped = opt('--skip', '');
  const said = res.notes.map((n) => `official: ${n}`);
  if (skipped) said.push(`official: ${[...fresh].join(', ')} rows measured ${new Date().toISOString()} (load average ${os.loadavg()[0].toFixed(1)}) by node bench/official.mjs --skip ${skipped}`);
  const kept = (report.notes ?? []).filter((n) => !String(n).startsWith('official: ') || (skipped && ![...fresh].some((r) => String(n).includes(` ${r} rows measured `))));
  report.notes = [...new Set([...kept, ...said])];
  report.official = { ...(report.official ?? {}), ...Object.fromEntries(Object.entries(res.official).filter(([, v]) => v !== undefined)) };
  fs.writeFileSync(reportPath, JSON.stringify(report, null, 1) + '\n');
  for (const r of res.rows) log(`${r.runtime.padEnd(28)} ${r.variant.padEnd(11)} ${String(r.step ?? '').padEnd(9)} t${r.threads} median ${r.median_ms.toFixed(1)} ms (min ${r.min_ms.toFixed(1)}, max ${r.max_ms.toFixed(1)}, ${r.reps} reps${r.cpu_median_ms != null ? `; thread CPU median ${r.cpu_median_ms.toFixed(1)} ms` : ''})`);
  log(`merged into ${path.relative(ROOT, reportPath)}`);
}
