/**
 * The first frame of an EMPTY timeline under headless Chromium's software WebGL (SwiftShader), on
 * the built app: a fresh context opens `?demo=0` (no link, no autosave, no demo: nothing to
 * generate), the case where the page once blocked for up to 31 s before it drew anything.
 *   node bench/emptyFirstFrame.mjs [--runs 3] [--baseline REF] [--out file.json]
 * Per visit, ms since the navigation started:
 *   first_frame_ms   the viewer's first draw (mark viewer:render1) shown: the first display frame
 *                    (requestAnimationFrame, watched from the start) after it;
 *   enhanced_ms      the full-quality step (mark viewer:enhance), if it came within the wait
 *                    (with pmrem_ms, its environment map made, and enhanced_render_ms, its first draw);
 *   max_block_ms     the longest gap of a 20 ms heartbeat in the page from navigation until 4 s
 *                    after enhance (or a 25 s wait for it): how long the page could not answer;
 *   block_before_first_ms  the same, only up to the first frame.
 * --baseline REF builds commit REF too and interleaves its visits with this tree's.
 */
import fs from 'node:fs';
import os from 'node:os';
import { startServer, withBrowser } from './chromium.mjs';
import { buildApp, buildRef, stats } from './firstFrame.mjs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const argv = process.argv.slice(2);
const opt = (k, d) => (argv.includes(k) ? argv[argv.indexOf(k) + 1] : d);
const runs = Number(opt('--runs', 3));
const baseRef = opt('--baseline');
const log = (m) => process.stderr.write(`[empty-first-frame] ${m}\n`);

async function visit(browser, url) {
  const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
  const page = await ctx.newPage();
  try {
    await page.addInitScript(() => {
      const beats = (window.__beats = []);
      const beat = () => { beats.push(performance.now()); setTimeout(beat, 20); };
      beat();
      // display frames from the start (rAF times): the first one after the first draw is when it was shown
      const rafs = (window.__rafs = []);
      const raf = () => { rafs.push(performance.now()); if (rafs.length < 50000) requestAnimationFrame(raf); };
      requestAnimationFrame(raf);
    });
    const load = os.loadavg()[0];
    await page.goto(url, { waitUntil: 'commit' });
    const r = await page.evaluate(async () => {
      const mark = (n) => performance.getEntriesByName(n, 'mark')[0]?.startTime;
      const t0 = performance.now();
      while (mark('viewer:render1') === undefined && performance.now() - t0 < 60e3) await new Promise((res) => setTimeout(res, 5));
      await new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res)));
      const r1 = mark('viewer:render1') ?? Infinity;
      const first = window.__rafs.find((t) => t > r1) ?? performance.now();
      while (mark('viewer:enhance') === undefined && performance.now() - t0 < 25e3) await new Promise((res) => setTimeout(res, 20));
      const enh = mark('viewer:enhance');
      await new Promise((res) => setTimeout(res, 4000));
      const b = window.__beats;
      let max = 0, at = 0, maxFirst = 0;
      for (let i = 1; i < b.length; i++) {
        const g = b[i] - b[i - 1];
        if (g > max) { max = g; at = b[i - 1]; }
        if (b[i] <= first && g > maxFirst) maxFirst = g;
      }
      return {
        first_frame_ms: Math.round(first), render1_ms: Math.round(mark('viewer:render1') ?? -1), enhanced_ms: enh === undefined ? null : Math.round(enh),
        max_block_ms: Math.round(max), max_block_at_ms: Math.round(at), block_before_first_ms: Math.round(maxFirst),
        pmrem_ms: Math.round(mark('viewer:pmrem') ?? -1), enhanced_render_ms: Math.round(mark('viewer:enhanced-render') ?? -1),
        renderer: window.__multiact?.viewer?.rendererInfo?.renderer ?? null,
      };
    });
    r.loadavg1 = load;
    return r;
  } finally {
    await ctx.close();
  }
}

const trees = [['tree', buildApp(ROOT)]];
if (baseRef) trees.push([`baseline ${baseRef}`, buildRef(ROOT, baseRef)]);
const out = { loadavg_start: os.loadavg() };
try {
  const servers = [];
  for (const [name, dir] of trees) servers.push([name, await startServer({ roots: { '/': dir } })]);
  await withBrowser(async (browser) => {
    for (let i = 0; i < runs; i++) {
      for (const [name, s] of servers) {
        const r = await visit(browser, `${s.url}/?demo=0`);
        (out[name] ??= { visits: [] }).visits.push(r);
        log(`${name} visit ${i + 1}: ${JSON.stringify(r)}`);
      }
    }
  });
  for (const [, s] of servers) await s.close();
} finally {
  for (const [, dir] of trees) fs.rmSync(dir, { recursive: true, force: true });
}
for (const [name] of trees) {
  const v = out[name].visits;
  for (const k of ['first_frame_ms', 'max_block_ms', 'block_before_first_ms', 'enhanced_ms']) {
    const s = stats(v.map((x) => x[k]).filter((x) => typeof x === 'number'));
    out[name][k] = s;
    if (!s) { console.log(`${name}: ${k}: none within the wait`); continue; }
    console.log(`${name}: ${k} median ${s.median_ms?.toFixed(0)} ms, min ${s.min_ms?.toFixed(0)}, max ${s.max_ms?.toFixed(0)} (${s.runs} visits)`);
  }
}
out.loadavg_end = os.loadavg();
console.log(`load average ${out.loadavg_start.map((x) => x.toFixed(1)).join('/')} -> ${out.loadavg_end.map((x) => x.toFixed(1)).join('/')}`);
if (opt('--out')) fs.writeFileSync(opt('--out'), JSON.stringify(out, null, 1));
