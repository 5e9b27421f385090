/**
 * First frame: time from navigation to the first generated frame on screen, on the BUILT app
 * (vite build of the working tree, served by our own isolated static server), opened with a
 * three-chip share link.
 *
 * 1. Open the app, drag three palette chips onto the timeline (as a user), wait until they are
 *    generated, read the share link (window.__multiact.shareUrl()).
 * 2. In a fresh browser context (no cache, no autosave), navigate to the link; in the page, wait
 *    until the viewer holds generated frames and two animation frames have been presented; report
 *    performance.now() then (ms since the navigation started), plus the app's own step/load times.
 * Repeated `runs` times; returns { median_ms, min_ms, max_ms, runs, link, detail } or
 * { value: null, reason } where the app cannot generate.
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { appReady, dragChip, waitGenerated } from '../tests/e2e/appHelpers.mjs';

export function buildApp(root) {
  const out = fs.mkdtempSync(path.join(os.tmpdir(), 'bench-dist-'));
  const r = spawnSync(process.execPath, [path.join(root, 'node_modules/vite/bin/vite.js'), 'build', '--bypass-lock', '--logLevel', 'warn', '--outDir', out, '--emptyOutDir'],
    { cwd: root, encoding: 'utf8', timeout: 10 * 60e3 });
  if (r.status !== 0) throw new Error(`vite build failed: ${(r.stderr || r.stdout).slice(-600)}`);
  return out;
}

/** Bytes of the built app by kind: js (all .js/.mjs), wasm, css, models (files under models/). */
export function distBytes(dir) {
  const acc = { js: 0, wasm: 0, css: 0, html: 0, models: 0, other: 0, js_files: 0 };
  const walk = (d, rel) => {
    for (const e of fs.readdirSync(d, { withFileTypes: true })) {
      const p = path.join(d, e.name), r = path.join(rel, e.name);
      if (e.isDirectory()) { walk(p, r); continue; }
      const n = fs.statSync(p).size;
      if (r.startsWith('models' + path.sep)) acc.models += n;
      else if (/\.(m?js)$/.test(e.name)) { acc.js += n; acc.js_files++; }
      else if (e.name.endsWith('.wasm')) acc.wasm += n;
      else if (e.name.endsWith('.css')) acc.css += n;
      else if (e.name.endsWith('.html')) acc.html += n;
      else acc.other += n;
    }
  };
  walk(dir, '');
  return acc;
}

export async function firstFrame(browserCtxFactory, url, { runs = 3, log = () => {} } = {}) {
  // 1. a share link with three chips
  let link;
  {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      await page.goto(url);
      await appReady(page, 60e3);
      const gen = await page.evaluate(() => window.__multiact.genStatus());
      if (gen.kind === 'error') return { value: null, reason: `the app reports an error: ${gen.text}` };
      const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
      if (labels.length < 3) return { value: null, reason: `the palette has ${labels.length} labels` };
      for (const l of labels.slice(0, 3)) await dragChip(page, l);
      await waitGenerated(page, 3, 180e3);
      link = await page.evaluate(() => window.__multiact.shareUrl());
    } catch (e) {
      return { value: null, reason: `could not make a three-chip link on the built app: ${e.message.slice(0, 300)}` };
    } finally {
      await ctx.close();
    }
  }
  const hash = link.slice(link.indexOf('#'));
  log(`first frame: link ${hash.slice(0, 40)}...`);
  // 2. navigate to it in fresh contexts
  const times = [], detail = [];
  for (let i = 0; i < runs; i++) {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      // status transitions (ms since navigation), recorded from document start
      await page.addInitScript(() => {
        const tl = (window.__benchTimeline = []);
        let last = '';
        const id = setInterval(() => {
          const m = window.__multiact;
          if (!m) return;
          const g = m.genStatus();
          const s = `${g.kind}: ${g.text}`;
          if (s !== last) { tl.push([Math.round(performance.now()), s]); last = s; }
          if (m.idle() && m.numFrames() > 0) clearInterval(id);
        }, 10);
      });
      await page.goto(url + hash, { waitUntil: 'commit' });
      const r = await page.evaluate(async () => {
        while (!(window.__multiact && window.__multiact.numFrames() > 0)) await new Promise((res) => setTimeout(res, 5));
        await new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res)));
        const t = performance.now();
        const nav = performance.getEntriesByType('navigation')[0];
        const res = performance.getEntriesByType('resource').map((e) => [e.name.split('/').pop(), Math.round(e.startTime), Math.round(e.responseEnd)]);
        const marks = performance.getEntriesByType('mark').map((e) => [e.name, Math.round(e.startTime)]).sort((a, b) => a[1] - b[1]);
        return { ms: t, marks, load_event_ms: nav?.loadEventEnd ?? null, step_times_ms: window.__multiact.app.stepTimes ?? null, status_timeline: window.__benchTimeline, resources: res };
      });
      times.push(r.ms);
      detail.push(r);
      // Let the page finish its work (the rest of the chain, the viewer's full-quality pass) before the
      // context closes: GPU-process work left queued would otherwise delay the next run's start.
      await page.evaluate(async () => {
        const t0 = performance.now();
        while (!window.__multiact.idle() && performance.now() - t0 < 60e3) await new Promise((res) => setTimeout(res, 20));
        for (let i = 0; i < 12; i++) await new Promise((res) => requestAnimationFrame(res));
      }).catch(() => {});
    } catch (e) {
      detail.push({ error: e.message.slice(0, 300) });
    } finally {
      await ctx.close();
    }
  }
  if (!times.length) return { value: null, reason: `no run reached a frame: ${JSON.stringify(detail).slice(0, 300)}` };
  times.sort((a, b) => a - b);
  return { median_ms: times[times.length >> 1], min_ms: times[0], max_ms: times[times.length - 1], runs: times.length, link: hash, detail };
}
