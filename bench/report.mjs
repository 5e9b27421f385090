/**
 * reports/bench.md from reports/bench.json: targets, the step table (with GFLOP/s vs the measured
 * ceiling of each runtime), before/after of each optimisation, the Python table, first frame,
 * bytes, CPU per frame, memory, notes. renderMarkdown(report) -> string. Also a CLI:
 *   node bench/report.mjs [reports/bench.json]   (rewrites the .md next to it)
 */
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';

const f = (x, d = 2) => (x === null || x === undefined || Number.isNaN(x) ? '-' : Number(x).toFixed(d));
const mb = (b) => (b === null || b === undefined ? '-' : `${(b / 1e6).toFixed(2)} MB`);

function ceilingOf(r, rep) {
  const c = rep.ceilings ?? {};
  const per = r.runtime.includes('wasm')
    ? (r.runtime.endsWith('chromium') ? c.wasm_simd128_chromium : c.wasm_simd128_node)?.best_gflops
    : r.runtime.includes('webgpu') ? null : c.native_sgemm_1thread?.best_gflops ?? rep.python?.sgemm_peak?.['1024']?.best_gflops;
  return per ? per * Math.max(1, r.threads) : null;
}

function gflops(r, flops) {
  const fl = flops?.[`${r.model}.${r.variant}.b${r.batch}`];
  return fl ? fl / r.median_ms / 1e6 : null;
}

function find(rows, q) {
  return rows.find((r) => Object.entries(q).every(([k, v]) => r[k] === v));
}

/**
 * The page-load figures with their load-insensitive companions: Chromium's CPU ms per visit (all
 * processes; renderer = page + worker + their compile threads, the worker thread alone being the
 * least load-sensitive; GPU = SwiftShader), the critical
 * path's phases (medians) and the 1-minute load average at each visit.
 */
function pageLoadLines(rep) {
  const L = [];
  const cp = (c) => Object.entries(c ?? {}).filter(([, v]) => v !== null).map(([k, v]) => `${k} ${f(v, 0)}`).join(', ');
  const one = (name, r) => {
    if (!r || r.median_ms === undefined) return;
    L.push(`  - ${name}: median ${f(r.median_ms, 0)} ms (min ${f(r.min_ms, 0)}, max ${f(r.max_ms, 0)}, ${r.runs} runs)` +
      (r.cpu_ms ? `; Chromium CPU per visit median ${f(r.cpu_ms.median_ms, 0)} ms (renderer ${f(r.renderer_cpu_ms, 0)}: generator worker thread ${f(r.worker_cpu_ms, 0)}, main thread ${f(r.main_cpu_ms, 0)}, thread pool ${f(r.compile_pool_cpu_ms, 0)}; GPU process ${f(r.gpu_cpu_ms, 0)})` : '') +
      (r.loadavg1 ? `; load average ${r.loadavg1.map((x) => f(x, 1)).join('/')}` : '') + '.');
    if (r.critical_path_median_ms) L.push(`    Critical path, median ms (phases overlap): ${cp(r.critical_path_median_ms)}.`);
  };
  L.push('- Page load (fresh context, headless Chromium, software WebGL; wall clock grows with the machine\'s load, CPU ms hardly):');
  one('first visit, 3-chip link', rep.first_frame);
  if (rep.first_frame_baseline) one(`the same visits of baseline ${rep.first_frame_baseline.ref} (interleaved with the above)`, rep.first_frame_baseline);
  const w = rep.first_frame_warm;
  if (w?.companions) ['visit 1 (cold)', 'visit 2 (service worker cache, the steps stored on visit 1)', 'visit 3 (service worker cache, ?stored=0: the model runs)'].forEach((n, i) => one(`warm visits, ${n}`, { ...([w.cold, w.warm, w.warm3][i] ?? {}), ...w.companions[i] }));
  else if (w?.warm) one('second visit (service worker cache)', w.warm);
  one('20-chip link, all generated, first visit', rep.twenty_chips);
  if (rep.page_load_loadavg) L.push(`  - Load average over the page-load runs: ${rep.page_load_loadavg.start?.map((x) => f(x, 1)).join('/')} at start, ${rep.page_load_loadavg.end?.map((x) => f(x, 1)).join('/')} at end.`);
  return L;
}

export function renderMarkdown(rep) {
  const rows = rep.rows ?? [];
  const L = [];
  L.push('# Bench: one model step');
  L.push('');
  L.push(`Bundle \`${rep.bundle_id}\` (${rep.models_dir}), generated ${rep.generated_at} by \`npm run bench\` (and \`python -m export bench\` for the Python rows and the variants).`);
  const s = rep.step ?? {};
  L.push(`Step: MACVAE prev_len ${s.prev_len}, trans_len ${s.trans_len}, curr_len ${s.curr_len} (the first label's default lengths, the app's prev_len rule); ACTOR length ${s.actor_len}.`);
  L.push(`Machine: ${rep.machine?.cpus} CPUs (${rep.machine?.cpu}), load average ${rep.machine?.loadavg_start?.map((x) => x.toFixed(1)).join('/')} at start, ${rep.machine?.loadavg_end?.map((x) => x.toFixed(1)).join('/')} at end: the CPUs were shared with training jobs, so medians carry their noise; min is the least disturbed run.`);
  L.push('Variants: `bundle` = the bundle file (what the page loads); `plain` = the same weights exported as the model is (onnx_export); `fast` = export/onnx/fast_attention.py (exact: folded two-vector cross-attention, generated frames only); `fast.ort` = + onnxruntime offline graph optimisation (extended); `fast.fp16w` = fp16-stored weights; `fast.int8` = dynamic int8 MatMul weights.');
  L.push('');
  // targets
  const chromeDef = (v) => find(rows, { runtime: 'ort-web-wasm-chromium', model: 'macvae', batch: 1, variant: v, page_default: true });
  const chrome1 = (v) => find(rows, { runtime: 'ort-web-wasm-chromium', model: 'macvae', batch: 1, variant: v, threads: 1 });
  L.push('## Targets');
  L.push('');
  L.push('| target | limit | measured (median) | met |');
  L.push('|---|---|---|---|');
  const tgt = (name, limit, val, unit = 'ms') => L.push(`| ${name} | ${limit} ${unit} | ${val === null || val === undefined ? 'not measured' : `${f(val, unit === 'MB' ? 2 : 1)} ${unit}`} | ${val === null || val === undefined ? '-' : val <= limit ? 'yes' : `no (+${f(val - limit, 1)} ${unit}, ${f(val / limit, 2)}x)`} |`);
  for (const v of ['bundle', 'plain', 'fast', 'fast.ort']) {
    const d = chromeDef(v), o = chrome1(v);
    if (d) tgt(`MACVAE b1, Chromium, page default (${d.threads} threads), ${v}`, 30, d.median_ms);
    if (o) tgt(`MACVAE b1, Chromium, 1-thread WASM, ${v}`, 50, o.median_ms);
  }
  tgt('first frame from a 3-chip share link (built app), first visit', 1000, rep.first_frame_ms);
  tgt('first frame from a 3-chip share link, second visit (service worker cache; the steps stored on visit 1)', 600, rep.first_frame_warm_ms);
  tgt('first frame from a 3-chip share link, later visit with ?stored=0 (service worker cache; the model runs)', 600, rep.first_frame_warm_model_ms);
  tgt('20-chip link, all generated, first visit', 2500, rep.twenty_chips_ms);
  for (const step of rep.official?.steps ?? []) {
    for (const v of ['fast', 'fast.fp16w', 'fast.int8', 'plain']) {
      const c = find(rows, { runtime: 'ort-web-wasm-chromium', model: 'official', variant: v, step, threads: 1 });
      const n = find(rows, { runtime: 'onnxruntime-python', model: 'official', variant: v, step, threads: 1 });
      if (c) tgt(`official-size step ${step}, ${v}, 1-thread WASM in Chromium`, 150, c.median_ms);
      if (n) tgt(`official-size step ${step}, ${v}, native (onnxruntime Python), 1 thread`, 50, n.median_ms);
    }
  }
  tgt('default models together (manifest files)', 10, rep.model_bytes?.total / 1e6, 'MB');
  if (rep.first_frame_ms === null || rep.first_frame_ms === undefined) L.push(`\nFirst frame not measured: ${rep.first_frame?.reason ?? 'skipped'}`);
  L.push('');
  // reading
  {
    L.push('## Reading');
    L.push('');
    const ch = (v, th = 1, b = 1) => find(rows, { runtime: 'ort-web-wasm-chromium', model: 'macvae', batch: b, variant: v, threads: th });
    const base = ch('plain') ? 'plain' : 'bundle';
    const a = ch(base), b = ch('fast');
    const fa = rep.flops?.[`macvae.${base}.b1`], fb = rep.flops?.[`macvae.fast.b1`];
    if (a && b && fa && fb) {
      L.push(`- Exact fast form (export/onnx/fast_attention.py): MACVAE step ${f(fa / 1e6, 0)} -> ${f(fb / 1e6, 0)} MFLOP (${f(fa / fb, 2)}x fewer); Chromium 1-thread WASM median ${f(a.median_ms, 1)} -> ${f(b.median_ms, 1)} ms (${f(a.median_ms / b.median_ms, 2)}x), min ${f(a.min_ms, 1)} -> ${f(b.min_ms, 1)} ms.`);
      const c = ceilingOf(b, rep);
      if (c) {
        const pct = (100 * fb) / b.min_ms / 1e6 / c;
        L.push(`- At its least disturbed run the fast step reaches ${f(fb / b.min_ms / 1e6, 1)} GFLOP/s in Chromium WASM, ${f(pct, 0)}% of the measured SIMD128 mul+add ceiling (${f(c, 1)} GFLOP/s, itself measured under the same load). Convolutions and MatMuls take over 90% of the step's kernel time (onnxruntime profile), so the rest of the gap is GEMM efficiency at these small shapes (L ~ 70 rows) and preemption; fewer FLOPs (the 315x315x5 postprocessor convolution is the largest part) or an idle machine are what is left.`);
      }
    }
    const d1 = find(rows, { runtime: 'ort-web-wasm-chromium', model: 'macvae', batch: 1, variant: 'bundle', threads: 1 });
    const dd = find(rows, { runtime: 'ort-web-wasm-chromium', model: 'macvae', batch: 1, variant: 'bundle', page_default: true });
    if (d1 && dd) L.push(`- Threads: the page default (${dd.threads} WASM threads, cross-origin isolated) ran the bundle step in ${f(dd.median_ms, 1)} ms median vs ${f(d1.median_ms, 1)} ms on 1 thread here: load average ${rep.machine?.loadavg_start?.[0]?.toFixed(1)} at the start. The page takes 1 thread on machines with <= 2 cores (src/worker/generator.worker.ts): under heavy load (average 17) a second thread made the step 4-17x slower, while on a lightly loaded machine it helps a little.`);
    L.push('- fp16 / int8: judged by the evaluation harness in `python -m export variants` (reports/variants.md: action FID and top-1 of each ONNX variant against the 95% interval of fp32, same inputs and noise). The page keeps loading fp32: the download target is met with it, and the web parity fixtures pin fp32 outputs. The rows here give their size and speed.');
    L.push('');
  }
  L.push('## Step times (ms)');
  L.push('');
  L.push('| runtime | model | variant | batch | threads | median | min | max | GFLOP/s | ceiling GFLOP/s | % of ceiling | session create |');
  L.push('|---|---|---|---|---|---|---|---|---|---|---|---|');
  for (const r of rows) {
    const g = gflops(r, rep.flops), c = ceilingOf(r, rep);
    L.push(`| ${r.runtime}${r.page_default ? ' (page default)' : ''} | ${r.model} | ${r.variant} | ${r.batch} | ${r.threads || 'gpu'} | ${f(r.median_ms)} | ${f(r.min_ms)} | ${f(r.max_ms)} | ${f(g, 1)} | ${f(c, 1)} | ${g && c ? f((100 * g) / c, 0) + '%' : '-'} | ${f(r.create_ms, 0)} |`);
  }
  L.push('');
  if (rep.chromium && !rep.chromium.webgpu_available) L.push(`WebGPU: not offered by this Chromium (${(rep.notes ?? []).filter((n) => n.startsWith('WebGPU')).join('; ') || 'no adapter'}); no hardware WebGPU rows.${rep.webgpu_swiftshader?.available ? ` With ${rep.webgpu_swiftshader.flags.join(' ')} it offers a SwiftShader (CPU-emulated) adapter: the ort-web-webgpu-swiftshader rows show the WebGPU path runs, at emulation speed, not a GPU's.` : ''}\n`);
  // FLOPs and ceilings
  L.push('## FLOPs per step and ceilings');
  L.push('');
  L.push('| model.variant.batch | MFLOP |');
  L.push('|---|---|');
  for (const [k, v] of Object.entries(rep.flops ?? {})) L.push(`| ${k} | ${f(v / 1e6, 1)} |`);
  const c = rep.ceilings ?? {};
  L.push('');
  L.push(`Ceilings per thread (best of reps): native sgemm 1024^3 (torch, 1 thread) ${f(c.native_sgemm_1thread?.best_gflops, 1)} GFLOP/s (median ${f(c.native_sgemm_1thread?.median_gflops, 1)}); WASM SIMD128 f32x4 mul+add (bench/wasm_peak) Node ${f(c.wasm_simd128_node?.best_gflops, 1)}, Chromium ${f(c.wasm_simd128_chromium?.best_gflops, 1)} GFLOP/s; relaxed-SIMD madd: ${c.wasm_relaxed_madd_node?.error ? 'not available in Node' : f(c.wasm_relaxed_madd_node?.best_gflops, 1)} / ${c.wasm_relaxed_madd_chromium?.error ? 'not available in Chromium' : f(c.wasm_relaxed_madd_chromium?.best_gflops, 1)}.`);
  L.push('');
  // before / after
  L.push('## Optimisations, before -> after (median ms [min])');
  L.push('');
  L.push('| change | runtime | model | batch | threads | before | after | speed-up (median) | bytes before -> after |');
  L.push('|---|---|---|---|---|---|---|---|---|');
  const pair = (label, rt, model, batch, qa, qb) => {
    const a = find(rows, { runtime: rt, model, batch, ...qa }), b = find(rows, { runtime: rt, model, batch, ...qb });
    if (!a || !b) return;
    const ba = rep.variant_bytes?.[`${model}.${a.variant}`], bb = rep.variant_bytes?.[`${model}.${b.variant}`];
    L.push(`| ${label} | ${rt} | ${model} | ${batch} | ${a.threads}->${b.threads} | ${f(a.median_ms)} [${f(a.min_ms)}] | ${f(b.median_ms)} [${f(b.min_ms)}] | ${f(a.median_ms / b.median_ms)}x | ${mb(ba)} -> ${mb(bb)} |`);
  };
  for (const rt of ['ort-web-wasm-chromium', 'ort-web-wasm-node', 'ort-node-native']) {
    for (const model of ['macvae', 'actor']) {
      for (const batch of [1, 4]) {
        const base = find(rows, { runtime: rt, model, batch, variant: 'plain', threads: 1 }) ? 'plain' : 'bundle';
        pair(`fast_attention (exact), ${base} -> fast`, rt, model, batch, { variant: base, threads: 1 }, { variant: 'fast', threads: 1 });
        pair('+ ORT offline optimisation', rt, model, batch, { variant: 'fast', threads: 1 }, { variant: 'fast.ort', threads: 1 });
        pair('fp16 weights', rt, model, batch, { variant: 'fast', threads: 1 }, { variant: 'fast.fp16w', threads: 1 });
        pair('int8 dynamic', rt, model, batch, { variant: 'fast', threads: 1 }, { variant: 'fast.int8', threads: 1 });
        pair('threads 1 -> 2', rt, model, batch, { variant: 'fast', threads: 1 }, { variant: 'fast', threads: 2 });
        pair('threads 1 -> page default', rt, model, batch, { variant: 'bundle', threads: 1 }, { variant: 'bundle', page_default: true });
      }
    }
  }
  L.push('');
  // python
  const py = rep.python;
  if (py) {
    L.push('## PyTorch eager vs onnxruntime (Python)');
    L.push('');
    L.push(`\`python -m export bench\` (torch ${py.torch}, onnxruntime ${py.onnxruntime}); weights: macvae ${py.weights?.macvae}, actor ${py.weights?.actor}. Max |output - plain PyTorch| per variant: ${Object.entries(py.parity_vs_plain_torch ?? {}).map(([k, v]) => `${k} ${v.toExponential(1)}`).join(', ')}.`);
    L.push('');
    L.push('| runtime | model | variant | batch | threads | median | min | max | GFLOP/s |');
    L.push('|---|---|---|---|---|---|---|---|---|');
    for (const r of py.rows ?? []) {
      const fl = py.flops?.[`${r.model}.${r.variant}.b${r.batch}`];
      L.push(`| ${r.runtime} | ${r.model} | ${r.variant} | ${r.batch} | ${r.threads} | ${f(r.median_ms)} | ${f(r.min_ms)} | ${f(r.max_ms)} | ${fl ? f(fl / r.median_ms / 1e6, 1) : '-'} |`);
    }
    L.push('');
  }
  L.push('## App, bytes, CPU per frame, memory');
  L.push('');
  const ff = rep.first_frame;
  if (ff && ff.median_ms !== undefined) L.push(`- First frame (navigation -> first generated frame presented, built app, 3-chip link, fresh context): median ${f(ff.median_ms, 0)} ms, min ${f(ff.min_ms, 0)}, max ${f(ff.max_ms, 0)} over ${ff.runs} runs; app step times in those runs: ${(ff.detail ?? []).map((d) => (d.step_times_ms ?? []).map((x) => x.toFixed(0)).join('/')).join('; ')} ms.`);
  else L.push(`- First frame: null (${ff?.reason ?? 'not run'}).`);
  const d0 = ff?.detail?.find((d) => d.status_timeline);
  if (d0) {
    L.push(`  Where the time went (first run, ms since navigation): load event ${f(d0.load_event_ms, 0)}; ${d0.status_timeline.map(([t, s]) => `${t}: ${s.replace(/\|/g, '/')}`).join('; ')}; frame on screen ${f(d0.ms, 0)}.`);
    L.push(`  Resources (start-end ms): ${(d0.resources ?? []).map(([n, a, b]) => `${n} ${a}-${b}`).join(', ')}.`);
  }
  for (const line of pageLoadLines(rep)) L.push(line);
  L.push(`- Models: ${Object.entries(rep.model_bytes ?? {}).map(([k, v]) => `${k} ${mb(v)}`).join(', ')}.`);
  L.push(`- Variant files: ${Object.entries(rep.variant_bytes ?? {}).map(([k, v]) => `${k} ${mb(v)}`).join(', ')}.`);
  const b = rep.bundle_bytes;
  if (b) L.push(`- Built app (vite build dist/): JS ${mb(b.js)} in ${b.js_files} files, WASM ${mb(b.wasm)}, CSS ${mb(b.css)}, models folder ${mb(b.models)}.`);
  const fc = rep.frame_cpu;
  if (fc) L.push(`- CPU per frame (Node, ${fc.source}, ${fc.passes} passes): ${Object.entries(fc.us_per_frame).map(([k, v]) => `${k} median ${f(v.median, 1)} us (min ${f(v.min, 1)}, max ${f(v.max, 1)})`).join('; ')}.`);
  const fin = rep.finish_cpu;
  if (fin) {
    const per = (c) => Object.entries(c.us_per_frame).map(([k, v]) => `${k} ${f(v.median, 1)}`).join(', ');
    L.push(`- Motion finishing per frame (${fin.source}; median us of ${fin.node.passes} passes; \`all\` = seams + ground + feet): Node ${per(fin.node)}; ` +
      (fin.chromium && !fin.chromium.error ? `Chromium ${per(fin.chromium)}` : `Chromium: ${fin.chromium?.error ?? 'skipped'}`) +
      `; one new step finished incrementally ${f(fin.node.incremental_last_step_ms, 2)} ms (Node). Target 200 us per frame in Node.`);
  }
  const pm = rep.peak_memory;
  if (pm) L.push(`- Peak memory: Node max RSS ${Object.entries(pm.node_max_rss_bytes ?? {}).map(([k, v]) => `${k} ${mb(v)}`).join(', ')}; Chromium bench page (measureUserAgentSpecificMemory) ${mb(pm.chromium_page_bytes)}.`);
  if (rep.notes?.length) {
    L.push('');
    L.push('## Notes');
    L.push('');
    for (const n of rep.notes) L.push(`- ${n}`);
  }
  return L.join('\n') + '\n';
}

if (process.argv[1] === fileURLToPath(import.meta.url)) {
  const p = process.argv[2] ?? 'reports/bench.json';
  fs.writeFileSync(p.replace(/\.json$/, '.md'), renderMarkdown(JSON.parse(fs.readFileSync(p, 'utf8'))));
}
