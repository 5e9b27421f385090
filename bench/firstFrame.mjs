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
 * Also: warmVisits (first and later visits with the service worker's cache) and twentyChips (a
 * 20-chip link until all are generated).
 */
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { appReady, dragChip, replaceWithLabels, waitGenerated } from '../tests/e2e/appHelpers.mjs';
import { cpuDelta, cpuSnapshot } from './procCpu.mjs';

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

/**
 * A share link of `n` chips: made as a user does (drag palette chips, wait until generated), or with
 * byEdit through the app's own edit API (replaceWithLabels: the palette's labels in turn, seeds
 * 2000 + i). byEdit is for long links: with 20 drags, waitGenerated(20) timed out at 600 s in stops 14
 * and 16 (cause not found).
 */
export async function makeLink(browserCtxFactory, url, n, { byEdit = false } = {}) {
  const ctx = await browserCtxFactory();
  const page = await ctx.newPage();
  page.setDefaultTimeout(120e3); // the drags' own waits too (30 s by default)
  try {
    const fresh = new URL(url);
    fresh.searchParams.set('demo', '0'); // an empty timeline, not the first visit's demo
    await page.goto(fresh.href);
    // generous waits: on a loaded machine the first load alone took over a minute
    await page.waitForFunction(() => window.__multiact !== undefined, null, { timeout: 300e3 });
    await appReady(page, 300e3);
    const gen = await page.evaluate(() => window.__multiact.genStatus());
    if (gen.kind === 'error') return { reason: `the app reports an error: ${gen.text}` };
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    if (labels.length < Math.min(n, 3)) return { reason: `the palette has ${labels.length} labels` };
    if (byEdit) {
      await replaceWithLabels(page, Array.from({ length: n }, (_, i) => labels[i % labels.length]), 2000);
    } else {
      for (let i = 0; i < n; i++) await dragChip(page, labels[i % labels.length]);
    }
    await waitGenerated(page, n, 600e3);
    const link = await page.evaluate(() => window.__multiact.shareUrl());
    return { hash: link.slice(link.indexOf('#')) };
  } catch (e) {
    return { reason: `could not make a ${n}-chip link on the built app: ${e.message.slice(0, 300)}` };
  } finally {
    await ctx.close();
  }
}

/**
 * One visit of `url` in `page`: navigation to the first generated frame on screen (until: 'first'),
 * or to every chip generated (until: n, a number). Returns ms since the navigation started, the
 * page's and the worker's marks, the status timeline and the resources fetched.
 */
export async function timeVisit(page, url, until = 'first') {
  await page.addInitScript(() => {
    if (window.__benchTimeline) return;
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
  const cpu0 = cpuSnapshot();
  const load = os.loadavg()[0];
  await page.goto(url, { waitUntil: 'commit' });
  const r = await page.evaluate(async (n) => {
    const done = () => {
      const m = window.__multiact;
      if (!m) return false;
      if (n === 'first') return m.numFrames() > 0;
      return m.timeline().segments.length === n && m.idle();
    };
    while (!done()) await new Promise((res) => setTimeout(res, 5));
    await new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res)));
    const t = performance.now();
    const nav = performance.getEntriesByType('navigation')[0];
    const res = performance.getEntriesByType('resource').map((e) => [e.name.split('/').pop(), Math.round(e.startTime), Math.round(e.responseEnd)]);
    const marks = performance.getEntriesByType('mark').map((e) => [e.name, Math.round(e.startTime)]).sort((a, b) => a[1] - b[1]);
    const mk = Object.fromEntries(marks);
    return {
      ms: t, marks, load_event_ms: nav?.loadEventEnd ?? null, step_times_ms: window.__multiact.app.stepTimes ?? null,
      stored_steps: window.__multiact.app.loop?.storedSteps ?? null,
      status_timeline: window.__benchTimeline, resources: res, controlled: !!navigator.serviceWorker?.controller,
      // the WASM runtime's start in the worker (fetch + compile + instantiate of the 14 MB module)
      runtime_start_ms: mk['worker:runtime'] !== undefined && mk['worker:start'] !== undefined ? mk['worker:runtime'] - mk['worker:start'] : null,
      models_fetch_ms: mk['worker:fetched'] !== undefined && mk['worker:load'] !== undefined ? mk['worker:fetched'] - mk['worker:load'] : null,
      time_origin: performance.timeOrigin,
    };
  }, until);
  r.cpu = cpuDelta(cpu0, cpuSnapshot());
  r.loadavg1 = load;
  r.worker = await workerTimeline(page, r.time_origin);
  r.critical_path = criticalPath(r);
  return r;
}

/**
 * The generator worker's own performance entries (its marks and the resources it fetched: the
 * onnxruntime chunk, the WASM build, the models), on the page's clock (ms since navigation).
 */
async function workerTimeline(page, pageOrigin) {
  const w = page.workers().find((x) => /generator\.worker/.test(x.url()));
  if (!w) return null;
  try {
    const e = await w.evaluate(() => ({
      origin: performance.timeOrigin,
      marks: performance.getEntriesByType('mark').map((m) => [m.name, m.startTime]),
      resources: performance.getEntriesByType('resource').map((x) => [x.name.split('/').pop(), x.startTime, x.responseEnd, x.transferSize]),
    }));
    const shift = e.origin - pageOrigin;
    return {
      marks: e.marks.map(([n, t]) => [n, Math.round(t + shift)]),
      resources: e.resources.map(([n, a, b, size]) => [n, Math.round(a + shift), Math.round(b + shift), size]),
    };
  } catch {
    return null;
  }
}

/**
 * The first frame's critical path in phases (ms each, from the page's and the worker's marks):
 * boot (navigation -> worker created), worker_start (-> worker script running), runtime (-> WASM
 * runtime started), models (load asked -> models fetched and hashed), session (-> first session
 * made), first_step (-> first step's result in the page), stored_step (a later visit's step from
 * the store: generator started -> step in the page), draw (-> first generated frame presented).
 * Phases that run in parallel overlap; `sum` is not the total. Wall clock, so it grows with load;
 * read it beside `cpu` (CPU ms of Chromium's processes over the same visit).
 */
export function criticalPath(r) {
  const m = Object.fromEntries((r.marks ?? []).map(([n, t]) => [n, t]));
  for (const [n, t] of r.worker?.marks ?? []) m[n] ??= t;
  const d = (a, b) => (m[a] !== undefined && m[b] !== undefined ? m[b] - m[a] : null);
  const wasm = r.worker?.resources?.find(([n]) => n.endsWith('.wasm'));
  return {
    boot: m['boot:worker'] ?? null,
    worker_start: d('boot:worker', 'worker:start'),
    runtime: d('worker:start', 'worker:runtime'),
    wasm_fetch: wasm ? wasm[2] - wasm[1] : null,
    wasm_requested: wasm ? wasm[1] : null,
    manifest: m['app:manifest'] ?? null,
    models: d('worker:load', 'worker:fetched'),
    session: m['worker:sessions'] !== undefined ? m['worker:sessions'] - Math.max(m['worker:runtime'] ?? 0, m['worker:fetched'] ?? 0) : null,
    // a step read from the store (r.stored_steps > 0 on a later visit) waits on no session: its
    // phase is the store read, from the generator's start to the step in the page
    first_step: r.stored_steps > 0 ? null : d('worker:sessions', 'app:step0'),
    stored_step: r.stored_steps > 0 ? d('app:generator', 'app:step0') : null,
    draw: m['app:step0'] !== undefined ? r.ms - m['app:step0'] : null,
    main_eval: m['main:eval'] ?? null,
  };
}

/** Lets the page finish its work (the rest of the chain, the viewer's full-quality pass) before the
 *  context closes or navigates: GPU-process work left queued would otherwise delay the next run. */
async function settle(page) {
  await page.evaluate(async () => {
    const t0 = performance.now();
    while (!window.__multiact.idle() && performance.now() - t0 < 60e3) await new Promise((res) => setTimeout(res, 20));
    for (let i = 0; i < 12; i++) await new Promise((res) => requestAnimationFrame(res));
  }).catch(() => {});
}

/** Until the page's service worker is active and controls it (or `ms` passed): true if it does. */
async function swControls(page, ms = 300e3) {
  return page.evaluate(async (limit) => {
    const t0 = performance.now();
    if (!navigator.serviceWorker) return false;
    await Promise.race([navigator.serviceWorker.ready, new Promise((r) => setTimeout(r, limit))]);
    while (!navigator.serviceWorker.controller && performance.now() - t0 < limit) await new Promise((r) => setTimeout(r, 50));
    return !!navigator.serviceWorker.controller;
  }, ms);
}

/**
 * Load-insensitive companions of a set of visits: medians of Chromium's CPU ms per visit (all
 * processes, and the renderer alone), of each critical-path phase, and the 1-minute load average
 * at each visit's start.
 */
export function companions(detail) {
  const ok = detail.filter((d) => d.ms !== undefined);
  const med = (xs) => stats(xs.filter((x) => typeof x === 'number'))?.median_ms ?? null;
  const phases = {};
  for (const k of Object.keys(ok[0]?.critical_path ?? {})) phases[k] = med(ok.map((d) => d.critical_path[k]));
  return {
    cpu_ms: stats(ok.map((d) => d.cpu?.total_ms).filter((x) => x !== undefined)),
    renderer_cpu_ms: med(ok.map((d) => d.cpu?.by_type?.renderer)),
    worker_cpu_ms: med(ok.map((d) => d.cpu?.renderer_threads?.DedicatedWorker)),
    main_cpu_ms: med(ok.map((d) => d.cpu?.renderer_threads?.main)),
    compile_pool_cpu_ms: med(ok.map((d) => d.cpu?.renderer_threads?.ThreadPoolForeg)),
    gpu_cpu_ms: med(ok.map((d) => d.cpu?.by_type?.['gpu-process'])),
    critical_path_median_ms: phases,
    loadavg1: ok.map((d) => d.loadavg1),
  };
}

export function stats(values) {
  const t = [...values].sort((a, b) => a - b);
  if (!t.length) return null;
  const med = t.length % 2 ? t[t.length >> 1] : (t[t.length / 2 - 1] + t[t.length / 2]) / 2;
  return { median_ms: med, min_ms: t[0], max_ms: t[t.length - 1], runs: t.length, values_ms: values.map((v) => Math.round(v)) };
}

export async function firstFrame(browserCtxFactory, url, { runs = 3, log = () => {} } = {}) {
  // 1. a share link with three chips
  const { hash, reason } = await makeLink(browserCtxFactory, url, 3);
  if (!hash) return { value: null, reason };
  log(`first frame: link ${hash.slice(0, 40)}...`);
  // 2. navigate to it in fresh contexts
  const times = [], detail = [];
  for (let i = 0; i < runs; i++) {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      const r = await timeVisit(page, url + hash);
      times.push(r.ms);
      detail.push(r);
      await settle(page);
    } catch (e) {
      detail.push({ error: e.message.slice(0, 300) });
    } finally {
      await ctx.close();
    }
  }
  if (!times.length) return { value: null, reason: `no run reached a frame: ${JSON.stringify(detail).slice(0, 300)}` };
  return { ...stats(times), ...companions(detail), link: hash, detail };
}

/**
 * The first visit of the same 3-chip link on several builds, interleaved (run i visits every build
 * once, in an order that rotates), so that a change is judged against its baseline under the same
 * load. `urls`: { name: url of a served build }. Returns { [name]: { median_ms, ..., cpu_ms,
 * critical_path_median_ms } }.
 */
export async function firstFrameInterleaved(browserCtxFactory, urls, { runs = 5, log = () => {} } = {}) {
  const names = Object.keys(urls);
  const { hash, reason } = await makeLink(browserCtxFactory, urls[names[0]], 3);
  if (!hash) return { value: null, reason };
  const acc = Object.fromEntries(names.map((n) => [n, { times: [], detail: [] }]));
  for (let i = 0; i < runs; i++) {
    const order = names.map((_, k) => names[(k + i) % names.length]);
    for (const n of order) {
      const ctx = await browserCtxFactory();
      const page = await ctx.newPage();
      try {
        const r = await timeVisit(page, urls[n] + hash);
        acc[n].times.push(r.ms);
        acc[n].detail.push(r);
        await settle(page);
      } catch (e) {
        acc[n].detail.push({ error: e.message.slice(0, 300) });
      } finally {
        await ctx.close();
      }
    }
    log(`interleaved run ${i + 1}: ${names.map((n) => `${n} ${Math.round(acc[n].times.at(-1) ?? NaN)} ms (cpu ${acc[n].detail.at(-1)?.cpu?.total_ms ?? '?'} ms)`).join(', ')}`);
  }
  return Object.fromEntries(names.map((n) => [n, acc[n].times.length
    ? { ...stats(acc[n].times), ...companions(acc[n].detail), link: hash, detail: acc[n].detail }
    : { value: null, reason: JSON.stringify(acc[n].detail).slice(0, 300) }]));
}

/**
 * A build of another commit of this repository (its tracked files, this checkout's node_modules),
 * for an interleaved comparison: returns the built folder.
 */
export function buildRef(root, ref) {
  const src = fs.mkdtempSync(path.join(os.tmpdir(), 'bench-ref-'));
  try {
    const tar = spawnSync('sh', ['-c', `git -C "${root}" archive "${ref}" | tar -x -C "${src}"`], { encoding: 'utf8' });
    if (tar.status !== 0) throw new Error(`git archive ${ref} failed: ${tar.stderr.slice(-300)}`);
    fs.symlinkSync(fs.realpathSync(path.join(root, 'node_modules')), path.join(src, 'node_modules'));
    return buildApp(src);
  } finally {
    fs.rmSync(src, { recursive: true, force: true });
  }
}

/**
 * First visit and later visits of a three-chip link, `runs` times, each in a fresh context with
 * service workers allowed: visit 1 (cold: nothing cached), then, once the page's service worker
 * controls it, visits 2 and 3 (warm: shell, WASM build and models from its cache). Visit 2 shows
 * the steps visit 1 stored (core/stepStore: no model step); visit 3 opens the link with `?stored=0`,
 * so the model runs on the warm caches (the runtime's start there also shows whether the browser's
 * code cache for the compiled WASM module came into play).
 * Returns { cold, warm (visit 2), warm3 (visit 3, the model path), runtime_start_ms {cold, warm, warm3}, detail }.
 */
export async function warmVisits(browserCtxFactory, url, { runs = 5, log = () => {} } = {}) {
  const { hash, reason } = await makeLink(browserCtxFactory, url, 3);
  if (!hash) return { value: null, reason };
  const visits = [[], [], []], runtime = [[], [], []], detail = [];
  for (let i = 0; i < runs; i++) {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      const row = [];
      for (let v = 0; v < 3; v++) {
        if (v > 0 && !(await swControls(page))) throw new Error('the service worker did not take control');
        if (v > 0) await page.goto('about:blank');
        const r = await timeVisit(page, (v === 2 ? `${url}?stored=0` : url) + hash);
        visits[v].push(r.ms);
        if (r.runtime_start_ms !== null) runtime[v].push(r.runtime_start_ms);
        row.push({ ms: Math.round(r.ms), stored_steps: r.stored_steps, controlled: r.controlled, runtime_start_ms: r.runtime_start_ms, models_fetch_ms: r.models_fetch_ms, marks: r.marks, cpu: r.cpu, loadavg1: r.loadavg1, critical_path: r.critical_path, worker: r.worker });
        await settle(page);
      }
      log(`visits run ${i + 1}: ${row.map((x) => `${x.ms} ms (runtime ${x.runtime_start_ms} ms)`).join(', ')}`);
      detail.push(row);
    } catch (e) {
      detail.push({ error: e.message.slice(0, 300) });
    } finally {
      await ctx.close();
    }
  }
  let moduleStore = null;
  {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      await page.goto(url);
      moduleStore = await probeModuleStore(page);
    } catch (e) {
      moduleStore = { stored: false, error: e.message.slice(0, 200) };
    } finally {
      await ctx.close();
    }
  }
  return {
    link: hash, module_in_indexeddb: moduleStore, cold: stats(visits[0]), warm: stats(visits[1]), warm3: stats(visits[2]),
    runtime_start_ms: { cold: stats(runtime[0]), warm: stats(runtime[1]), warm3: stats(runtime[2]) },
    companions: [0, 1, 2].map((v) => companions(detail.filter((row) => Array.isArray(row)).map((row) => row[v]))), detail,
  };
}

/**
 * Whether this browser can keep a compiled WebAssembly.Module itself (the other way to skip the
 * compile on a second visit): structured-clones one into IndexedDB. Chromium refuses it (the
 * serialisation was removed); then only the code cache of streaming compiles remains.
 */
export async function probeModuleStore(page) {
  return page.evaluate(async () => {
    // the smallest valid module: magic + version
    const mod = await WebAssembly.compile(new Uint8Array([0, 97, 115, 109, 1, 0, 0, 0]));
    try {
      const db = await new Promise((res, rej) => { const r = indexedDB.open('bench-wasm-probe', 1); r.onupgradeneeded = () => r.result.createObjectStore('m'); r.onsuccess = () => res(r.result); r.onerror = () => rej(r.error); });
      await new Promise((res, rej) => { const tx = db.transaction('m', 'readwrite'); tx.objectStore('m').put(mod, 'k'); tx.oncomplete = res; tx.onerror = () => rej(tx.error); tx.onabort = () => rej(tx.error); });
      db.close();
      return { stored: true };
    } catch (e) {
      return { stored: false, error: `${e.name}: ${e.message}` };
    }
  });
}

/** A 20-chip link, all generated, first visit (fresh context each run): ms from navigation. */
export async function twentyChips(browserCtxFactory, url, { runs = 5, log = () => {} } = {}) {
  const { hash, reason } = await makeLink(browserCtxFactory, url, 20, { byEdit: true });
  if (!hash) return { value: null, reason };
  log(`twenty chips: link ${hash.slice(0, 40)}...`);
  const times = [], detail = [];
  for (let i = 0; i < runs; i++) {
    const ctx = await browserCtxFactory();
    const page = await ctx.newPage();
    try {
      const r = await timeVisit(page, url + hash, 20);
      times.push(r.ms);
      detail.push({ ms: Math.round(r.ms), step_times_ms: r.step_times_ms, runtime_start_ms: r.runtime_start_ms, cpu: r.cpu, loadavg1: r.loadavg1, critical_path: r.critical_path });
      await settle(page);
    } catch (e) {
      detail.push({ error: e.message.slice(0, 300) });
    } finally {
      await ctx.close();
    }
  }
  if (!times.length) return { value: null, reason: `no run generated all 20: ${JSON.stringify(detail).slice(0, 300)}` };
  return { ...stats(times), ...companions(detail), link: hash, detail };
}
