/**
 * The cost of onnxruntime's graph optimiser in headless Chromium (WASM, 1 thread), per bundled
 * model: `graphOptimizationLevel` 'all' vs 'disabled', interleaved rounds, each in a fresh page
 * with the runtime already started (bench/page/sessionOptions.html):
 *   node bench/sessionOptions.mjs [--rounds 4] [--models public/models] [--kinds actor,macvae]
 * Per level: CPU ms of the renderer process (from /proc, so it holds under load) for making the
 * session + its first run, and per later run (20 runs); wall ms beside; the largest |difference|
 * between the two levels' first outputs. Prints JSON.
 */
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, withBrowser } from './chromium.mjs';
import { cpuDelta, cpuSnapshot } from './procCpu.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const rounds = Number(opt('--rounds', 4));
const modelsDir = path.resolve(ROOT, opt('--models', 'public/models'));
const kinds = opt('--kinds', 'actor,macvae').split(',');
const manifest = JSON.parse(fs.readFileSync(path.join(modelsDir, 'manifest.json'), 'utf8'));
const LEVELS = ['all', 'disabled'];
const med = (xs) => { const s = [...xs].sort((a, b) => a - b); return s.length ? (s.length % 2 ? s[s.length >> 1] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2) : null; };
const rendererCpu = (a, b) => cpuDelta(a, b)?.by_type?.renderer ?? null;

const server = await startServer({ roots: { '/bench/': path.join(ROOT, 'bench'), '/ort/': path.join(ROOT, 'node_modules/onnxruntime-web/dist'), '/models/': modelsDir } });
const res = { loadavg_start: os.loadavg(), rounds, results: {} };
try {
  await withBrowser(async (browser) => {
    for (const kind of kinds) {
      const m = manifest.models.find((x) => x.kind === kind);
      if (!m) continue;
      const acc = Object.fromEntries(LEVELS.map((l) => [l, { create_run1_cpu: [], run_cpu: [], create_ms: [], run1_ms: [], run_ms: [], first: null }]));
      for (let r = 0; r < rounds; r++) {
        for (const level of r % 2 ? [...LEVELS].reverse() : LEVELS) {
          const ctx = await browser.newContext();
          const page = await ctx.newPage();
          try {
            await page.goto(`${server.url}/bench/page/sessionOptions.html?kind=${kind}&level=${level}&latent=${m.latent}`);
            await page.waitForFunction(() => window.ready === true, null, { timeout: 300e3 });
            await new Promise((ok) => setTimeout(ok, 300));
            let c0 = cpuSnapshot();
            await page.evaluate(() => window.go());
            await page.waitForFunction(() => window.phase1 === true, null, { timeout: 300e3 });
            const a = acc[level];
            a.create_run1_cpu.push(rendererCpu(c0, cpuSnapshot()));
            c0 = cpuSnapshot();
            await page.evaluate(() => window.go2());
            await page.waitForFunction(() => window.result !== undefined, null, { timeout: 300e3 });
            a.run_cpu.push(rendererCpu(c0, cpuSnapshot()) / 20);
            const out = await page.evaluate(() => window.result);
            a.create_ms.push(out.create_ms); a.run1_ms.push(out.run1_ms); a.run_ms.push(med(out.run_ms));
            a.first ??= out.first;
          } finally {
            await ctx.close();
          }
        }
        process.stderr.write(`[session-options] ${kind} round ${r + 1}/${rounds}, load ${os.loadavg()[0].toFixed(1)}\n`);
      }
      const [x, y] = [acc.all.first, acc.disabled.first];
      let diff = 0;
      for (let i = 0; i < Math.min(x.length, y.length); i++) diff = Math.max(diff, Math.abs(x[i] - y[i]));
      res.results[kind] = {
        max_abs_diff_first_output: diff,
        ...Object.fromEntries(LEVELS.map((l) => [l, {
          create_and_first_run_cpu_ms: { median: med(acc[l].create_run1_cpu), values: acc[l].create_run1_cpu },
          later_run_cpu_ms: { median: med(acc[l].run_cpu), values: acc[l].run_cpu },
          wall_ms: { create: med(acc[l].create_ms), run1: med(acc[l].run1_ms), run: med(acc[l].run_ms) },
        }])),
      };
    }
  });
} finally {
  await server.close();
}
res.loadavg_end = os.loadavg();
console.log(JSON.stringify(res, (k, v) => (typeof v === 'number' && !Number.isInteger(v) && k !== 'max_abs_diff_first_output' ? Math.round(v * 10) / 10 : v), 1));
