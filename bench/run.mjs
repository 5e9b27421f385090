/**
 * npm run bench [-- --models public/models] [--reps 20] [--warmup 3] [--quick] [--runs 5]
 *     [--skip node,chromium,webgpu-swiftshader,first-frame,warm,twenty,official,cpu,finish]
 *
 * One MACVAE step (batch 1 and 4) and one ACTOR step on: onnxruntime-web WASM in Node (1 and 2
 * threads), onnxruntime-node native (1 and 2), onnxruntime-web WASM in headless Chromium on our
 * own cross-origin-isolated bench page (1 thread and the app's default thread count), WebGPU where
 * Chromium offers it. Models: the bundle's files ("bundle", what the page loads) and, where
 * `python -m export bench` wrote them to export/.cache/bench/<bundle id>/, the same weights exported
 * plain and fast, and the optimised variants of fast.
 * Also: FLOPs per step (python -m export flops) and the GFLOP/s achieved vs the measured ceilings
 * (native sgemm, WASM SIMD128 mul+add), first frame of the built app from a share link, JS bundle
 * bytes, CPU time per frame of FK and the viewer's bone update, motion finishing per frame in Node and
 * in Chromium (bench/finish.mjs, on a 20-step timeline of the bundle), peak memory.
 * First visit, warm visits (the service worker's cache) and a 20-chip link: first_frame_ms,
 * first_frame_warm_ms, twenty_chips_ms (medians over --runs). The official-size model on a synthetic
 * checkpoint (bench/official.mjs): rows with model "official" and a variant.
 * Prints a table, writes reports/bench.json (keeping its "python" key) and reports/bench.md.
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { benchNode } from './node.mjs';
import { SWIFTSHADER_WEBGPU_ARGS, benchChromium, benchWebgpu, startServer, withBrowser } from './chromium.mjs';
import { buildApp, distBytes, firstFrame, twentyChips, warmVisits } from './firstFrame.mjs';
import { benchOfficial } from './official.mjs';
import { measurePeak } from './wasm_peak/peak.mjs';
import { renderMarkdown } from './report.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const quick = argv.includes('--quick');
const modelsDir = path.resolve(ROOT, opt('--models', 'public/models'));
const reps = Number(opt('--reps', quick ? 5 : 20));
const runs = Number(opt('--runs', quick ? 1 : 5));
const warmup = Number(opt('--warmup', quick ? 1 : 3));
const skip = new Set(opt('--skip', '').split(',').filter(Boolean));
const reportPath = path.resolve(ROOT, opt('--report', 'reports/bench.json'));
const log = (m) => process.stderr.write(`[bench] ${m}\n`);

const manifest = JSON.parse(fs.readFileSync(path.join(modelsDir, 'manifest.json'), 'utf8'));
const variantsDir = path.resolve(ROOT, opt('--variants', path.join('export/.cache/bench', manifest.id)));
const VARIANTS = ['plain', 'fast', 'fast.ort', 'fast.fp16w', 'fast.int8'];
const files = {};
for (const m of manifest.models) {
  files[`${m.kind}.bundle`] = path.join(modelsDir, m.file);
  for (const v of VARIANTS) {
    const p = path.join(variantsDir, `${m.kind}.${v}.onnx`);
    if (fs.existsSync(p)) files[`${m.kind}.${v}`] = p;
  }
}
const main = Object.fromEntries(Object.entries(files).filter(([k]) => /\.(bundle|plain|fast)$/.test(k)));
log(`models ${modelsDir} (${manifest.id}); variants: ${Object.keys(files).join(', ')}`);

const report = fs.existsSync(reportPath) ? JSON.parse(fs.readFileSync(reportPath, 'utf8')) : {};
const out = {
  generated_at: new Date().toISOString(), models_dir: path.relative(ROOT, modelsDir), bundle_id: manifest.id,
  machine: { cpus: os.cpus().length, cpu: os.cpus()[0]?.model, loadavg_start: os.loadavg() },
  step: null, rows: [], notes: [], model_bytes: {}, variant_bytes: {},
};
for (const m of manifest.models) out.model_bytes[m.kind] = fs.statSync(path.join(modelsDir, m.file)).size;
out.model_bytes.total = manifest.models.reduce((a, m) => a + out.model_bytes[m.kind], 0);
for (const [k, p] of Object.entries(files)) out.variant_bytes[k] = fs.statSync(p).size;
const { stepLengths } = await import('./page/step.mjs');
out.step = stepLengths(manifest);

// FLOPs and the native ceiling (Python)
{
  const args = ['-m', 'export', 'flops', '--step', modelsDir, '--peak', '--json', ...Object.entries(files).flatMap(([k, p]) => ['--file', `${k}=${p}`])];
  const r = spawnSync('python', args, { cwd: ROOT, encoding: 'utf8', timeout: 10 * 60e3 });
  if (r.status === 0) {
    const j = JSON.parse(r.stdout.trim().split('\n').pop());
    out.flops = j.step;
    out.ceilings = { native_sgemm_1thread: j.sgemm_1024 };
  } else {
    out.notes.push(`python -m export flops failed: ${r.stderr.slice(-300)}`);
  }
}
out.ceilings = { ...(out.ceilings ?? {}), wasm_simd128_node: await measurePeak(), wasm_relaxed_madd_node: await measurePeak({ fma: true }) };

if (!skip.has('node')) {
  const job = { manifest, files, batches: [1, 4], reps, warmup };
  const jobPath = path.join(os.tmpdir(), `bench-job-${process.pid}.json`);
  const mainJob = { ...job, files: main };
  let res = benchNode(job, [{ runtime: 'web', threads: 1 }, { runtime: 'native', threads: 1 }], jobPath, log);
  const res2 = benchNode(mainJob, [{ runtime: 'web', threads: 2 }, { runtime: 'native', threads: 2 }], jobPath, log);
  fs.rmSync(jobPath, { force: true });
  out.rows.push(...res.rows, ...res2.rows);
  out.notes.push(...res.notes, ...res2.notes);
  out.versions = { ...res.versions, ...res2.versions };
  out.peak_memory = { node_max_rss_bytes: { ...res.max_rss_bytes, ...res2.max_rss_bytes } };
}

let built = null;
// the bench page's server: the page, onnxruntime-web, the files it times, and the app's thread rule
const benchRoots = {
  '/bench/': path.join(ROOT, 'bench'), '/ort/': path.join(ROOT, 'node_modules/onnxruntime-web/dist'), '/models/': modelsDir,
  '/variants/': variantsDir, '/src/worker/': path.join(ROOT, 'src/worker'),
};
const urls = Object.fromEntries(Object.entries(files).map(([k, p]) => [k, (p.startsWith(modelsDir) ? '/models/' : '/variants/') + path.basename(p)]));
if (!skip.has('chromium') || !skip.has('first-frame')) {
  await withBrowser(async (browser) => {
    out.chromium_version = browser.version();
    if (!skip.has('chromium')) {
      const server = await startServer({ roots: benchRoots });
      const plan = (keys, threads) => keys.flatMap((key) => [1, 4].map((batch) => ({ key, batch, threads })));
      try {
        const res = await benchChromium(browser, {
          url: server.url, manifest, files: urls, reps, warmup, webgpuKeys: Object.keys(main),
          plans: [plan(Object.keys(files), 1), plan(Object.keys(main), 'default')],
        }, log);
        out.rows.push(...res.rows);
        out.notes.push(...res.notes, ...(res.webgpu?.notes ?? []));
        out.chromium = { env: res.env, webgpu_available: res.webgpu?.available ?? false };
        out.ceilings.wasm_simd128_chromium = res.wasm_peak?.simd128_muladd;
        out.ceilings.wasm_relaxed_madd_chromium = res.wasm_peak?.relaxed_madd;
        out.peak_memory = { ...(out.peak_memory ?? {}), chromium_page_bytes: res.memory_bytes };
      } finally {
        await server.close();
      }
    }
    if (!skip.has('first-frame')) {
      try {
        log('vite build of the app ...');
        built = buildApp(ROOT);
        out.bundle_bytes = distBytes(built);
        const server = await startServer({ roots: { '/': built } });
        try {
          const ctx = () => browser.newContext({ viewport: { width: 1280, height: 800 } });
          const r = await firstFrame(ctx, server.url + '/', { runs, log });
          out.first_frame_ms = r.median_ms ?? null;
          out.first_frame = r;
          if (!skip.has('warm')) {
            log('first and later visits (service worker cache) ...');
            const w = await warmVisits(ctx, server.url + '/', { runs, log });
            out.first_frame_warm_ms = w.warm?.median_ms ?? null;
            out.first_frame_warm_model_ms = w.warm3?.median_ms ?? null;
            out.first_frame_warm = w;
          }
          if (!skip.has('twenty')) {
            log('20-chip link, first visit ...');
            const t = await twentyChips(ctx, server.url + '/', { runs, log });
            out.twenty_chips_ms = t.median_ms ?? null;
            out.twenty_chips = t;
          }
        } finally {
          await server.close();
        }
      } catch (e) {
        out.first_frame_ms = null;
        out.first_frame = { value: null, reason: e.message.slice(0, 400) };
      }
    }
  });
}
if (built) fs.rmSync(built, { recursive: true, force: true });

if (!skip.has('chromium') && !skip.has('webgpu-swiftshader')) {
  // A software WebGPU adapter (extra flags): checks the WebGPU path runs; CPU-emulated, not GPU speed.
  await withBrowser(async (browser) => {
    const server = await startServer({ roots: benchRoots });
    try {
      log('chromium WebGPU on SwiftShader ...');
      const res = await benchWebgpu(browser, { url: server.url, manifest, files: urls, webgpuKeys: Object.keys(files).filter((k) => k.endsWith('.bundle')), batches: [1], reps: Math.min(reps, 5), warmup: 1 }, 'ort-web-webgpu-swiftshader');
      out.rows.push(...res.rows);
      out.notes.push(...(res.notes ?? []).map((n) => `SwiftShader WebGPU: ${n}`));
      out.webgpu_swiftshader = { available: res.available, flags: SWIFTSHADER_WEBGPU_ARGS };
    } finally {
      await server.close();
    }
  }, { extraArgs: SWIFTSHADER_WEBGPU_ARGS });
}

if (!skip.has('official')) {
  try {
    const res = await benchOfficial({ reps: Math.min(reps, 7), warmup: Math.min(warmup, 2), skip, log });
    out.rows.push(...res.rows);
    out.notes.push(...res.notes.map((n) => `official: ${n}`));
    out.official = res.official;
  } catch (e) {
    out.official = null;
    out.notes.push(`official: ${e.message.slice(0, 400)}`);
  }
}

if (!skip.has('cpu')) {
  try {
    const { build } = await import('vite');
    const cacheDir = path.join(ROOT, 'node_modules/.cache/multiact-bench');
    await build({ configFile: false, publicDir: false, logLevel: 'warn', root: ROOT, build: { ssr: path.join(ROOT, 'bench/cpu/frameCpu.ts'), outDir: cacheDir, emptyOutDir: true } });
    const { frameCpu } = await import(pathToFileURL(path.join(cacheDir, 'frameCpu.js')).href);
    const ort = await import('onnxruntime-node');
    const { stepFeeds } = await import('./page/step.mjs');
    const s = await ort.InferenceSession.create(files['actor.bundle'] ?? files['macvae.bundle']);
    const kind = files['actor.bundle'] ? 'actor' : 'macvae';
    const res = await s.run(stepFeeds(ort, manifest, kind, 1));
    const n = kind === 'actor' ? out.step.actor_len : out.step.trans_len + out.step.curr_len;
    const frames = new Float32Array(res[Object.keys(res)[0]].data.subarray(0, n * 315));
    await s.release();
    const body = manifest.body?.file ? path.join(modelsDir, manifest.body.file) : path.join(modelsDir, 'body.bin');
    out.frame_cpu = { source: `${kind} step output (${n} frames) on ${path.basename(body)}`, ...frameCpu(new Uint8Array(fs.readFileSync(body)), frames) };
  } catch (e) {
    out.frame_cpu = null;
    out.notes.push(`frame cpu: ${e.message.slice(0, 300)}`);
  }
}

if (!skip.has('finish') && manifest.models.some((m) => m.kind === 'macvae')) {
  try {
    const { finishCost } = await import('./finish.mjs');
    out.finish_cpu = (await finishCost({ modelsDir, steps: 20, chromium: !skip.has('chromium'), log })).cost;
  } catch (e) {
    out.finish_cpu = null;
    out.notes.push(`finish cpu: ${e.message.slice(0, 300)}`);
  }
}

out.machine.loadavg_end = os.loadavg();
const final = { ...report, ...out, python: report.python ?? null };
fs.mkdirSync(path.dirname(reportPath), { recursive: true });
fs.writeFileSync(reportPath, JSON.stringify(final, null, 1) + '\n');
const md = renderMarkdown(final);
fs.writeFileSync(reportPath.replace(/\.json$/, '.md'), md);
process.stdout.write(md.split('\n## ')[0] + '\n');
log(`wrote ${path.relative(ROOT, reportPath)} and .md`);
