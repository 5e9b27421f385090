/**
 * Motion finishing (src/core/finish) on the bundled models' own output.
 *
 *   node bench/finish.mjs [--models public/models] [--sequences 8] [--steps 20] [--skip chromium]
 *     -> reports/finish.json and reports/finish.md: quality figures, finishing on vs off, per step of
 *        `sequences` 20-step timelines (random walks over the bundle's seen label pairs, seeded), and
 *        the CPU cost per frame in Node and in headless Chromium.
 *   npm run bench calls finishCost() for its "finish" rows.
 *
 * Generation: the app's loop (src/core/multiact) on onnxruntime-node (native CPU; the motion is the
 * same as the page's up to float rounding). bench/cpu/finishCpu.ts holds the measured code and the
 * metric definitions; it is built with vite (for Node: --ssr; for the page: an ES module).
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const ENTRY = path.join(ROOT, 'bench/cpu/finishCpu.ts');

async function buildNode() {
  const { build } = await import('vite');
  const outDir = path.join(ROOT, 'node_modules/.cache/multiact-finish');
  await build({ configFile: false, publicDir: false, logLevel: 'warn', root: ROOT, build: { ssr: ENTRY, outDir, emptyOutDir: true } });
  return import(pathToFileURL(path.join(outDir, 'finishCpu.js')).href + `?t=${Date.now()}`);
}

async function buildPage() {
  const { build } = await import('vite');
  const outDir = fs.mkdtempSync(path.join(os.tmpdir(), 'bench-finish-'));
  await build({
    configFile: false, publicDir: false, logLevel: 'warn', root: ROOT,
    build: { outDir, emptyOutDir: true, minify: true, lib: { entry: ENTRY, formats: ['es'], fileName: () => 'finishCpu.js' }, rollupOptions: { external: ['onnxruntime-web'] } },
  });
  fs.writeFileSync(path.join(outDir, 'index.html'), '<!doctype html><meta charset="utf-8"><title>finish bench</title><script type="module">import * as m from "./finishCpu.js"; window.finishMod = m; window.finishReady = true;</script>');
  return outDir;
}

/** A seeded random walk of `n` labels over the manifest's seen pairs (any label where none follow). */
export function labelWalk(manifest, n, seed) {
  let s = seed >>> 0;
  const rand = () => { s = (s + 0x6d2b79f5) >>> 0; let t = s; t = Math.imul(t ^ (t >>> 15), t | 1); t ^= t + Math.imul(t ^ (t >>> 7), t | 61); return ((t ^ (t >>> 14)) >>> 0) / 4294967296; };
  const next = new Map();
  for (const { prev: a, next: b } of manifest.pairs_seen ?? []) { if (!next.has(a)) next.set(a, []); next.get(a).push(b); }
  const pick = (xs) => xs[Math.floor(rand() * xs.length)];
  const labels = [pick(manifest.labels)];
  while (labels.length < n) labels.push(pick(next.get(labels[labels.length - 1]) ?? manifest.labels));
  const seeds = labels.map(() => Math.floor(rand() * 2 ** 32) >>> 0);
  return { labels, seeds };
}

async function nodeRunner(mod, modelsDir, manifest) {
  const ort = await import('onnxruntime-node');
  const specs = manifest.models.map((e) => ({ kind: e.kind, bytes: new Uint8Array(fs.readFileSync(path.join(modelsDir, e.file))), output: e.outputs[0].name }));
  return mod.OrtStepRunner.create(ort, specs, { executionProviders: ['cpu'], graphOptimizationLevel: 'all', intraOpNumThreads: 1 });
}

/** This process' CPU time (user + system), ms. */
const processCpuMs = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };

/** CPU time of finishing per frame in Node and (unless skipped) headless Chromium, on one generated timeline. */
export async function finishCost({ modelsDir = path.join(ROOT, 'public/models'), steps = 20, passes = 9, chromium = true, log = () => {} } = {}) {
  const mod = await buildNode();
  const manifestText = fs.readFileSync(path.join(modelsDir, 'manifest.json'), 'utf8');
  const manifest = JSON.parse(manifestText);
  const runner = await nodeRunner(mod, modelsDir, manifest);
  const { labels, seeds } = labelWalk(manifest, steps, 1);
  log(`finish: generating ${steps} steps ...`);
  const g = await mod.generate(runner, manifestText, labels, seeds);
  await runner.release();
  const bodyBytes = new Uint8Array(fs.readFileSync(path.join(modelsDir, manifest.body?.file ?? 'body.bin')));
  const out = { source: `${steps}-step timeline of ${manifest.id} (${g.frames.length / 315} frames)`, node: mod.finishCpu(bodyBytes, g.frames, g.steps, passes, () => performance.now(), processCpuMs), chromium: null };
  if (chromium) out.chromium = await chromiumCost(modelsDir, manifest, g, passes, log).catch((e) => ({ error: e.message.slice(0, 300) }));
  return { cost: out, generated: g, manifest, mod, bodyBytes };
}

async function chromiumCost(modelsDir, manifest, g, passes, log) {
  const { startServer, withBrowser } = await import('./chromium.mjs');
  const page = await buildPage();
  const data = fs.mkdtempSync(path.join(os.tmpdir(), 'bench-finish-data-'));
  fs.writeFileSync(path.join(data, 'frames.bin'), Buffer.from(g.frames.buffer, g.frames.byteOffset, g.frames.byteLength));
  fs.writeFileSync(path.join(data, 'steps.json'), JSON.stringify(g.steps));
  const server = await startServer({ roots: { '/f/': page, '/models/': modelsDir, '/data/': data } });
  try {
    log('finish: headless Chromium ...');
    return await withBrowser(async (browser) => {
      const p = await (await browser.newContext()).newPage();
      await p.goto(`${server.url}/f/index.html`);
      await p.waitForFunction(() => window.finishReady === true, null, { timeout: 60e3 });
      const r = await p.evaluate(async ({ body, passes }) => {
        const get = async (u) => new Uint8Array(await (await fetch(u)).arrayBuffer());
        const frames = new Float32Array((await get('/data/frames.bin')).buffer);
        const steps = await (await fetch('/data/steps.json')).json();
        return { ...window.finishMod.finishCpu(await get(`/models/${body}`), frames, steps, passes), userAgent: navigator.userAgent };
      }, { body: manifest.body?.file ?? 'body.bin', passes });
      return r;
    });
  } finally {
    await server.close();
    fs.rmSync(page, { recursive: true, force: true });
    fs.rmSync(data, { recursive: true, force: true });
  }
}

/**
 * The same figures on the real test split (export/.cache/corpus, when built): every labelled segment
 * of a test sequence is a "step", a segment boundary inside a sequence a "seam" (continuous motion).
 */
function realTest(mod, bodyBytes, log) {
  const corpus = path.join(ROOT, 'export/.cache/corpus');
  if (!fs.existsSync(path.join(corpus, 'motion.npy'))) return null;
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'finish-real-'));
  const py = `import json, sys, numpy as np
c, out = sys.argv[1], sys.argv[2]
seqs = [s for s in json.load(open(c + '/sequences.json')) if s['split'] == 'test']
M = np.load(c + '/motion.npy', mmap_mode='r')
np.concatenate([np.asarray(M[s['start']:s['start'] + s['length']], np.float32) for s in seqs]).tofile(out + '/frames.bin')
json.dump([{'len': s['length'], 'segments': [[g['start'], g['end']] for g in s['segments']]} for s in seqs], open(out + '/seqs.json', 'w'))`;
  const r = spawnSync('python', ['-c', py, corpus, tmp], { encoding: 'utf8' });
  try {
    if (r.status !== 0) { log(`real test figures skipped: ${r.stderr.slice(-200)}`); return null; }
    const buf = fs.readFileSync(path.join(tmp, 'frames.bin'));
    const all = new Float32Array(buf.buffer, buf.byteOffset, buf.byteLength / 4);
    const acc = Object.fromEntries(METRICS.map((m) => [m, []]));
    let off = 0, n = 0;
    for (const q of JSON.parse(fs.readFileSync(path.join(tmp, 'seqs.json'), 'utf8'))) {
      const f = all.subarray(off * 315, (off + q.len) * 315);
      off += q.len;
      if (q.segments[0][0] !== 0) continue;
      const res = q.segments.map(([a, b]) => ({ transLen: 0, currLen: b - a }));
      mod.quality(bodyBytes, f, f, q.segments.map(([a]) => ({ start: a, transLen: 0 })), res).forEach((x, k) => {
        if (res[k].currLen < 8) return;
        n++;
        for (const m of METRICS) if (m !== 'action_dev_cm' && Number.isFinite(x[m])) acc[m].push(x[m]);
      });
    }
    return { segments: n, ...Object.fromEntries(METRICS.filter((m) => m !== 'action_dev_cm').map((m) => [m, mean(acc[m])])) };
  } finally {
    fs.rmSync(tmp, { recursive: true, force: true });
  }
}

function mean(xs) {
  const v = xs.filter((x) => Number.isFinite(x));
  return v.length ? v.reduce((a, b) => a + b, 0) / v.length : NaN;
}

const METRICS = ['seam_jump_cm', 'in_clip_cm', 'lowest_foot_cm', 'penetration_cm', 'skate_cm_s', 'action_dev_cm'];

async function main() {
  const argv = process.argv.slice(2);
  const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
  const modelsDir = path.resolve(ROOT, opt('--models', 'public/models'));
  const nSeq = Number(opt('--sequences', 8)), nSteps = Number(opt('--steps', 20));
  const skip = new Set(opt('--skip', '').split(',').filter(Boolean));
  const log = (m) => process.stderr.write(`[finish] ${m}\n`);
  const load0 = os.loadavg();
  const { cost, mod, manifest, bodyBytes } = await finishCost({ modelsDir, steps: nSteps, chromium: !skip.has('chromium'), log });
  const manifestText = fs.readFileSync(path.join(modelsDir, 'manifest.json'), 'utf8');
  const runner = await nodeRunner(mod, modelsDir, manifest);
  const per = { raw: [], finished: [] }; // [seq][step] quality
  const reports = [];
  const walks = [];
  for (let q = 0; q < nSeq; q++) {
    const w = labelWalk(manifest, nSteps, 100 + q);
    walks.push(w.labels);
    const g = await mod.generate(runner, manifestText, w.labels, w.seeds);
    const fin = mod.finishAll(bodyBytes, g.frames, g.steps);
    per.raw.push(mod.quality(bodyBytes, g.frames, g.frames, g.steps, g.results));
    per.finished.push(mod.quality(bodyBytes, fin.frames, g.frames, g.steps, g.results));
    reports.push(fin.reports);
    log(`sequence ${q + 1}/${nSeq}: ${w.labels.slice(0, 4).join(', ')}, ...`);
  }
  await runner.release();
  const byStep = {};
  for (const kind of ['raw', 'finished']) {
    byStep[kind] = {};
    for (const m of METRICS) byStep[kind][m] = Array.from({ length: nSteps }, (_, k) => mean(per[kind].map((s) => s[k][m])));
  }
  const overall = {};
  for (const kind of ['raw', 'finished']) {
    overall[kind] = {};
    for (const m of METRICS) overall[kind][m] = mean(per[kind].flatMap((s) => s.map((x) => x[m])));
  }
  const real = { in_clip_cm: 0.67, lowest_foot_cm: 0.657, penetration_cm: 0, skate_cm_s: 5.179 };
  const realTestFigures = realTest(mod, bodyBytes, log);
  const fr = overall.finished, rw = overall.raw;
  const lowest = byStep.finished.lowest_foot_cm;
  const targets = {
    seam_jump: { value: fr.seam_jump_cm, limit: 1.2 * real.in_clip_cm, pass: fr.seam_jump_cm <= 1.2 * real.in_clip_cm, text: 'seam jump <= 1.2 x real in-clip per-frame motion (0.67 cm)' },
    skate: { value: fr.skate_cm_s / real.skate_cm_s, limit: 1.1, pass: fr.skate_cm_s <= 1.1 * real.skate_cm_s, text: 'foot skate ratio (planted slide / real corpus 5.18 cm/s) <= 1.1' },
    lowest_foot: { value: lowest, limit: [real.lowest_foot_cm - 0.5, real.lowest_foot_cm + 0.5], pass: lowest.every((h) => Math.abs(h - real.lowest_foot_cm) <= 0.5), text: 'lowest-foot height within +-0.5 cm of real test (0.657 cm) at every step' },
    penetration: { value: Math.max(...byStep.finished.penetration_cm), limit: 0.5, pass: Math.max(...byStep.finished.penetration_cm) <= 0.5, text: 'penetration <= 0.5 cm at every step' },
    cost: { value: cost.node.us_per_frame.all.median / 1000, limit: 0.2, pass: cost.node.us_per_frame.all.median <= 200, text: 'finishing <= 0.2 ms per frame in Node (52 joints)' },
  };
  const report = {
    generated_at: new Date().toISOString(), bundle: manifest.id, sequences: nSeq, steps: nSteps, walks,
    definitions: 'bench/cpu/finishCpu.ts (quality); real references: reports/eval.json (lowest foot, real test), reports/corpus.json (foot slide, corpus mean), the in-clip figure of issue #16',
    real, real_test_same_definitions: realTestFigures, overall, by_step: byStep, targets, cost,
    finish_reports_mean: {
      seam_cm: mean(reports.flatMap((r) => r.slice(1).map((x) => x.seamCm))),
      ground_lift_cm_step20: mean(reports.map((r) => r[r.length - 1].groundLiftCm)),
      foot_lock_cm: mean(reports.flatMap((r) => r.map((x) => x.footLockCm))),
    },
    machine: { cpus: os.cpus().length, cpu: os.cpus()[0]?.model, loadavg_start: load0, loadavg: os.loadavg() },
  };
  fs.writeFileSync(path.join(ROOT, 'reports/finish.json'), JSON.stringify(report, null, 1) + '\n');
  const f2 = (x) => (Number.isFinite(x) ? x.toFixed(2) : '-');
  const md = [
    '# Motion finishing on the bundled models (`node bench/finish.mjs`)', '',
    `${nSeq} timelines of ${nSteps} steps (${manifest.id}; random walks over the seen label pairs), the shown frames with finishing off (raw) and on (seams, ground, feet). Definitions: bench/cpu/finishCpu.ts.`, '',
    '"real" = the references of issue #16 and reports/eval.json / corpus.json; "real test" = the same definitions on the real test split\'s labelled segments (a segment boundary as the seam)' + (realTestFigures ? ` (${realTestFigures.segments} segments).` : ' (corpus not built: skipped).'), '',
    '| figure | raw | finished | real | real test |', '|---|---|---|---|---|',
    ...METRICS.map((m) => `| ${m} | ${f2(rw[m])} | ${f2(fr[m])} | ${real[m] !== undefined ? real[m] : '-'} | ${realTestFigures && realTestFigures[m] !== undefined ? f2(realTestFigures[m]) : '-'} |`), '',
    '| target | value | limit | pass |', '|---|---|---|---|',
    ...Object.values(targets).map((t) => `| ${t.text} | ${Array.isArray(t.value) ? `${f2(Math.min(...t.value))} .. ${f2(Math.max(...t.value))}` : f2(t.value)} | ${Array.isArray(t.limit) ? t.limit.map(f2).join(' .. ') : f2(t.limit)} | ${t.pass ? 'yes' : 'NO'} |`), '',
    'Per step (mean over the timelines): lowest foot cm raw / finished; seam jump cm raw / finished', '',
    '| step | ' + Array.from({ length: nSteps }, (_, k) => k + 1).join(' | ') + ' |', '|---|' + '---|'.repeat(nSteps),
    '| lowest foot raw | ' + byStep.raw.lowest_foot_cm.map(f2).join(' | ') + ' |',
    '| lowest foot finished | ' + byStep.finished.lowest_foot_cm.map(f2).join(' | ') + ' |',
    '| seam jump raw | ' + byStep.raw.seam_jump_cm.map(f2).join(' | ') + ' |',
    '| seam jump finished | ' + byStep.finished.seam_jump_cm.map(f2).join(' | ') + ' |', '',
    `Cost per frame (${cost.source}), median us: Node ${Object.entries(cost.node.us_per_frame).map(([k, v]) => `${k} ${v.median.toFixed(1)}`).join(', ')}; ` +
      (cost.chromium && !cost.chromium.error ? `Chromium ${Object.entries(cost.chromium.us_per_frame).map(([k, v]) => `${k} ${v.median.toFixed(1)}`).join(', ')}` : `Chromium: ${cost.chromium?.error ?? 'skipped'}`) +
      `; one new step incrementally: ${cost.node.incremental_last_step_ms.toFixed(2)} ms (Node).`, '',
    `Node process CPU time per frame (user + system, less sensitive to other load), median us: ${Object.entries(cost.node.cpu_us_per_frame ?? {}).map(([k, v]) => `${k} ${v.median.toFixed(1)}`).join(', ')}. ` +
      `Load average (1, 5, 15 min) at the start: ${load0.map((x) => x.toFixed(2)).join(', ')}; at the end: ${os.loadavg().map((x) => x.toFixed(2)).join(', ')} (${os.cpus().length} CPUs).`, '',
  ].join('\n');
  fs.writeFileSync(path.join(ROOT, 'reports/finish.md'), md);
  process.stdout.write(md);
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  main().catch((e) => { process.stderr.write(`${e.stack}\n`); process.exit(1); });
}
