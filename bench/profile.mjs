/**
 * Per-operator kernel time of one model step in onnxruntime-web WASM (Node, 1 thread), from
 * onnxruntime's own profiler: median over runs of each op type's summed kernel time.
 *   node bench/profile.mjs <model.onnx> [macvae|actor] [--models public/models] [--runs 30]
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { stepFeeds } from './page/step.mjs';

const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const file = argv[0];
const kind = argv[1] && !argv[1].startsWith('--') ? argv[1] : 'macvae';
const manifest = JSON.parse(fs.readFileSync(path.join(opt('--models', 'public/models'), 'manifest.json'), 'utf8'));
const runs = Number(opt('--runs', 30));
let txt;
if (argv.includes('--child')) { // the profile goes to stdout, so the parent reads the child's
  const ort = await import('onnxruntime-web');
  ort.env.wasm.numThreads = 1;
  const s = await ort.InferenceSession.create(fs.readFileSync(file), { executionProviders: ['wasm'], graphOptimizationLevel: 'all', enableProfiling: true });
  const feeds = stepFeeds(ort, manifest, kind, 1);
  for (let i = 0; i < runs; i++) await s.run(feeds);
  s.endProfiling();
  process.exit(0);
} else {
  const r = spawnSync(process.execPath, [process.argv[1], ...argv, '--child'], { encoding: 'utf8', maxBuffer: 256 << 20 });
  if (r.status !== 0) throw new Error(`profile child failed: ${r.stderr.slice(-400)}`);
  txt = r.stdout;
}
const ev = JSON.parse(txt.slice(txt.indexOf('['), txt.lastIndexOf(']') + 1));
const modelRuns = ev.filter((e) => e.name === 'model_run').slice(Math.min(5, runs - 1));
const per = new Map();
for (const r of modelRuns) {
  const sum = new Map();
  for (const e of ev) {
    if (e.cat === 'Node' && e.name.endsWith('kernel_time') && e.ts >= r.ts && e.ts <= r.ts + r.dur) {
      sum.set(e.args.op_name, (sum.get(e.args.op_name) ?? 0) + e.dur);
    }
  }
  for (const [k, v] of sum) per.set(k, [...(per.get(k) ?? []), v]);
}
const med = (xs) => { const s2 = [...xs].sort((a, b) => a - b); return s2[s2.length >> 1]; };
const rows = [...per].map(([k, v]) => [k, med(v) / 1e3]).sort((a, b) => b[1] - a[1]);
const tot = rows.reduce((a, r) => a + r[1], 0);
console.log(`${file}: ${modelRuns.length} runs, min model_run ${(Math.min(...modelRuns.map((r) => r.dur)) / 1e3).toFixed(2)} ms (profiling on)`);
for (const [k, v] of rows.slice(0, 12)) console.log(`${k.padEnd(26)} ${v.toFixed(2).padStart(8)} ms ${((100 * v) / tot).toFixed(0).padStart(4)}%`);
