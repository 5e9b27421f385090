/**
 * Only the page-load measurements of bench/run.mjs (vite build, COOP/COEP server, headless Chromium
 * with the bench's flags):
 *   node bench/firstFrameOnly.mjs [--runs 5] [--warm] [--twenty] [--baseline REF] [--out file.json]
 *        [--merge reports/bench.json]
 * first visit of a 3-chip link (first_frame_ms); with --warm, first and later visits with the
 * service worker's cache (first_frame_warm_ms: visit 2, the stored steps; first_frame_warm_model_ms:
 * visit 3, ?stored=0, the model on the warm caches); with --twenty, a 20-chip link until all are
 * generated (twenty_chips_ms). --merge writes those keys into a bench.json (keeping the rest) and
 * re-renders its .md. --baseline REF also builds commit REF and interleaves its first visits with
 * this tree's (first_frame_baseline), to judge a change under the same load.
 * Beside each wall-clock figure: Chromium's CPU ms per visit (cpu_ms, from /proc), the critical
 * path's phases and the load average at each visit (bench/firstFrame.mjs criticalPath, companions).
 */
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, withBrowser } from './chromium.mjs';
import { buildApp, buildRef, firstFrame, firstFrameInterleaved, twentyChips, warmVisits } from './firstFrame.mjs';
import { renderMarkdown } from './report.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const runs = Number(opt('--runs', 5));
const log = (m) => process.stderr.write(`[first-frame] ${m}\n`);
const cpuLine = (r) => (r?.cpu_ms ? `; Chromium CPU per visit median ${r.cpu_ms.median_ms} ms (renderer ${r.renderer_cpu_ms}: worker thread ${r.worker_cpu_ms}, main thread ${r.main_cpu_ms}, thread pool ${r.compile_pool_cpu_ms}; GPU ${r.gpu_cpu_ms}); phases ${JSON.stringify(r.critical_path_median_ms, (k, v) => (typeof v === 'number' ? Math.round(v) : v))}; load ${r.loadavg1.map((x) => x.toFixed(1)).join('/')}` : '');
const line = (name, r) => (r?.median_ms !== undefined ? `${name}: median ${r.median_ms.toFixed(0)} ms, min ${r.min_ms.toFixed(0)}, max ${r.max_ms.toFixed(0)} over ${r.runs} runs${cpuLine(r)}` : `${name}: ${JSON.stringify(r).slice(0, 300)}`);
const baseRef = opt('--baseline');
const built = buildApp(ROOT);
const baseBuilt = baseRef ? buildRef(ROOT, baseRef) : null;
const out = { loadavg_start: os.loadavg() };
try {
  const server = await startServer({ roots: { '/': built } });
  const baseServer = baseBuilt ? await startServer({ roots: { '/': baseBuilt } }) : null;
  try {
    await withBrowser(async (browser) => {
      const ctx = () => browser.newContext({ viewport: { width: 1280, height: 800 } });
      if (baseServer) {
        const r = await firstFrameInterleaved(ctx, { tree: server.url + '/', baseline: baseServer.url + '/' }, { runs, log });
        out.first_frame = r.tree ?? r;
        out.first_frame_baseline = { ref: baseRef, ...(r.baseline ?? {}) };
        console.log(line(`first frame, first visit, baseline ${baseRef}`, out.first_frame_baseline));
      } else out.first_frame = await firstFrame(ctx, server.url + '/', { runs, log });
      out.first_frame_ms = out.first_frame.median_ms ?? null;
      console.log(line('first frame, first visit', out.first_frame));
      if (argv.includes('--warm')) {
        out.first_frame_warm = await warmVisits(ctx, server.url + '/', { runs, log });
        out.first_frame_warm_ms = out.first_frame_warm.warm?.median_ms ?? null;
        out.first_frame_warm_model_ms = out.first_frame_warm.warm3?.median_ms ?? null;
        const w = out.first_frame_warm;
        console.log(line('visit 1 (cold)', w.cold));
        console.log(line('visit 2 (warm, the steps stored on visit 1)', w.warm));
        console.log(line('visit 3 (warm, ?stored=0: the model runs)', w.warm3));
        for (const k of ['cold', 'warm', 'warm3']) console.log(line(`  WASM runtime start in the worker, ${k}`, w.runtime_start_ms?.[k]));
        (w.companions ?? []).forEach((c, v) => console.log(`  visit ${v + 1}${cpuLine(c)}`));
        console.log(`  WebAssembly.Module into IndexedDB: ${JSON.stringify(w.module_in_indexeddb)}`);
      }
      if (argv.includes('--twenty')) {
        out.twenty_chips = await twentyChips(ctx, server.url + '/', { runs, log });
        out.twenty_chips_ms = out.twenty_chips.median_ms ?? null;
        console.log(line('20-chip link, all generated', out.twenty_chips));
      }
    });
  } finally {
    await server.close();
    await baseServer?.close();
  }
} finally {
  fs.rmSync(built, { recursive: true, force: true });
  if (baseBuilt) fs.rmSync(baseBuilt, { recursive: true, force: true });
}
out.loadavg_end = os.loadavg();
if (opt('--out')) fs.writeFileSync(opt('--out'), JSON.stringify(out, null, 1));
if (opt('--merge')) {
  const p = path.resolve(ROOT, opt('--merge'));
  const rep = fs.existsSync(p) ? JSON.parse(fs.readFileSync(p, 'utf8')) : {};
  for (const [k, v] of Object.entries(out)) if (!k.startsWith('loadavg')) rep[k] = v;
  rep.page_load_loadavg = { start: out.loadavg_start, end: out.loadavg_end };
  if (!baseRef) delete rep.first_frame_baseline; // a comparison from an earlier run no longer holds
  fs.writeFileSync(p, JSON.stringify(rep, null, 1) + '\n');
  fs.writeFileSync(p.replace(/\.json$/, '.md'), renderMarkdown(rep));
  log(`merged into ${path.relative(ROOT, p)} and its .md`);
}
