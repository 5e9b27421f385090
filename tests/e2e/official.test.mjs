/**
 * A converted official-layout MultiAct folder in the built page, and a user's SMPL-H body.
 * The model is tests/fixtures/official/ (a tiny SYNTHETIC checkpoint in the official layout,
 * random weights, 53 labels, body null), copied into the served build as models/official/.
 * The SMPL-H npz is synthetic too (random numbers in the real layout, a few hundred vertices),
 * written here with the page's own npz writer (src/core/npy.ts).
 * Run: node --test tests/e2e/official.test.mjs
 */
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { pathToFileURL } from 'node:url';
import { transformWithOxc } from 'vite';
import { buildOnce, decodePng, diffPixels, frames, hookReady, OUT_DIR, ROOT, startApp } from './harness.mjs';
import { dragChip, openFresh, waitGenerated } from './appHelpers.mjs';

const FIXTURE = path.join(ROOT, 'tests/fixtures/official');
const SCREENS = path.join(ROOT, 'reports/screens');

/** The page's npz writer (TypeScript) compiled for Node. */
async function loadNpy() {
  const src = fs.readFileSync(path.join(ROOT, 'src/core/npy.ts'), 'utf8');
  const { code } = await transformWithOxc(src, 'npy.ts', { lang: 'ts' });
  fs.mkdirSync(OUT_DIR, { recursive: true });
  const file = path.join(ROOT, 'tests/e2e/out', `npy-${process.pid}.mjs`);
  fs.writeFileSync(file, code);
  process.once('exit', () => fs.rmSync(file, { force: true }));
  return import(pathToFileURL(file).href);
}

/** Deterministic uniform [0, 1) numbers. */
function rng(seed) {
  let s = seed >>> 0;
  return () => { s = (Math.imul(s, 1664525) + 1013904223) >>> 0; return s / 2 ** 32; };
}

const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
  20, 22, 23, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50];

/**
 * A synthetic SMPL-H model in the real layout: per joint an octahedron (6 vertices, 8 faces) of
 * random size around a rest joint position, so the body is a visible chain of blobs. Skin weights
 * are random (mostly the own joint), J_regressor averages each joint's vertices, shapedirs and
 * posedirs are random. `omit` drops a key, `bad` gives a key a wrong shape.
 */
function smplhArrays(restJoints, { seed = 7, omit = null, bad = null } = {}) {
  const r = rng(seed);
  const J = 52, V = 6, N = J * V, F = J * 8;
  const v = new Float32Array(3 * N), f = new Int32Array(3 * F), w = new Float64Array(N * J), jr = new Float64Array(J * N);
  const dirs = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
  const tri = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
  for (let j = 0; j < J; j++) {
    const rad = j >= 22 ? 0.012 + 0.01 * r() : 0.05 + 0.05 * r();
    for (let k = 0; k < V; k++) {
      const i = j * V + k;
      for (let a = 0; a < 3; a++) v[3 * i + a] = restJoints[3 * j + a] + rad * dirs[k][a] * (0.7 + 0.6 * r());
      const own = 0.7 + 0.3 * r();
      w[i * J + j] = own;
      const other = PARENTS[j] >= 0 ? PARENTS[j] : 1;
      w[i * J + other] += 1 - own;
      jr[j * N + i] = 1 / V;
    }
    tri.forEach((t, q) => { for (let a = 0; a < 3; a++) f[3 * (j * 8 + q) + a] = j * V + t[a]; });
  }
  const kt = new Int32Array(2 * J);
  for (let j = 0; j < J; j++) { kt[j] = PARENTS[j]; kt[J + j] = j; }
  const rand = (n, s) => Float32Array.from({ length: n }, () => (r() - 0.5) * s);
  const arrays = {
    v_template: { dtype: '<f4', shape: [N, 3], data: v },
    f: { dtype: '<i4', shape: [F, 3], data: f },
    weights: { dtype: '<f8', shape: [N, J], data: w },
    J_regressor: { dtype: '<f8', shape: [J, N], data: jr },
    kintree_table: { dtype: '<i4', shape: [2, J], data: kt },
    shapedirs: { dtype: '<f4', shape: [N, 3, 10], data: rand(N * 30, 0.01) },
    posedirs: { dtype: '<f4', shape: [N, 3, 459], data: rand(N * 3 * 459, 0.001) },
  };
  if (omit) delete arrays[omit];
  if (bad === 'weights') arrays.weights = { dtype: '<f8', shape: [N, 40], data: new Float64Array(N * 40) };
  return { arrays, N };
}

function keep(name) {
  fs.mkdirSync(SCREENS, { recursive: true });
  fs.copyFileSync(path.join(OUT_DIR, `${name}.png`), path.join(SCREENS, `${name}.png`));
}

/** The palette of 53 labels scrolls: bring the chip into view, then drag it like a mouse user. */
async function drag(page, label) {
  await page.locator(`.palette-chip[data-label="${label}"]`).scrollIntoViewIfNeeded();
  await dragChip(page, label);
}

async function canvasShot(app, page, name) {
  await frames(page, 3);
  return decodePng(await app.screenshot(page, name));
}

describe('official MultiAct folder and SMPL-H body', { timeout: 1_500_000 }, () => {
  let app, npy;
  before(async () => {
    npy = await loadNpy();
    const { dir } = await buildOnce();
    const dst = path.join(dir, 'models/official');
    fs.mkdirSync(dst, { recursive: true });
    for (const f of ['manifest.json', 'macvae.onnx']) fs.copyFileSync(path.join(FIXTURE, f), path.join(dst, f));
    app = await startApp({ viewport: { width: 1280, height: 820 } });
  });
  after(async () => { await app?.close(); });

  it('?model=official: 53 labels, no ACTOR, 5 chips generated from the neutral pose, the body moves', async (t) => {
    const { page, errors } = await openFresh(app, '?model=official');
    assert.equal(await page.evaluate(() => window.__multiact.modelId()), 'multiact-official');
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    assert.equal(labels.length, 53);
    const prompt = await page.locator('.smplh-prompt').textContent();
    assert.match(prompt, /load your SMPL-H/);
    assert.match(prompt, /CC0/);
    assert.equal(await page.locator('.smplh-prompt').isVisible(), true);
    const pick = [labels[0], labels[10], labels[21], labels[33], labels[52]];
    await drag(page, pick[0]);
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: 60_000 });
    const first = await page.evaluate(() => window.__multiact.numFrames());
    for (const l of pick.slice(1)) await drag(page, l);
    const ms = await waitGenerated(page, 5, 300_000);
    const n = await page.evaluate(() => window.__multiact.numFrames());
    const tl = await page.evaluate(() => window.__multiact.timeline());
    assert.deepEqual(tl.segments.map((s) => s.label), pick);
    const planned = await page.evaluate(() => {
      const a = window.__multiact.app;
      return a.timeline.segments.reduce((s, g) => s + g.duration + (g.transition ?? a.manifest.defaultLengths[g.label].transition), 0);
    });
    assert.equal(n, planned, 'every step has a transition (no ACTOR: step 1 starts from the neutral pose)');
    assert.ok(n > first, `frames grew from ${first} to ${n}`);
    const all = await page.evaluate(() => window.__multiact.frames());
    assert.ok(all.every(Number.isFinite), 'all frames finite');
    assert.notEqual((await page.evaluate(() => window.__multiact.genStatus())).kind, 'error');
    t.diagnostic(`official fixture: 5 steps, ${first} -> ${n} frames, ${ms} ms after the last drop`);
    assert.match(await page.evaluate(() => window.__multiact.shareUrl()), /[?&]model=official/, 'the share link reopens this model');

    await page.evaluate(() => { const v = window.__multiact.viewer; v.seek(0); v.play(); });
    const box = await page.locator('canvas.viewer-canvas').boundingBox();
    const a = await canvasShot(app, page, 'official-playing-a');
    await page.waitForTimeout(800);
    const b = await canvasShot(app, page, 'official-playing-b');
    const d = diffPixels(a, b, box);
    t.diagnostic(`${d.changed} of ${d.total} canvas pixels changed in 0.8 s`);
    assert.ok(d.changed > 300, `only ${d.changed} pixels changed while playing`);
    keep('official-playing-b');
    assert.deepEqual(errors, []);

    // --- SMPL-H: the body re-skins live; timeline and motion stay.
    const rest = await page.evaluate(() => Array.from(window.__multiact.viewer.body.restJoints));
    const cc0 = await page.evaluate(() => window.__multiact.bodyVertices());
    const { arrays, N } = smplhArrays(rest);
    const good = Buffer.from(npy.writeNpz(arrays));
    await page.evaluate(() => { const v = window.__multiact.viewer; v.pause(); v.seek(40); });
    const before = await canvasShot(app, page, 'official-cc0-body');
    await page.locator('#smplh-file').setInputFiles({ name: 'synthetic_smplh.npz', mimeType: 'application/octet-stream', buffer: good });
    await page.waitForFunction((k) => window.__multiact.bodyVertices() === k, N, { timeout: 30_000 });
    const msg = await page.evaluate(() => window.__multiact.smplhMessage());
    assert.equal(msg.error, false, msg.text);
    assert.match(msg.text, new RegExp(`${N} vertices`));
    assert.match(msg.text, /J_regressor/);
    assert.match(msg.text, /posedirs\) are in the file and applied before linear blend skinning/);
    assert.equal(await page.locator('.smplh-prompt').isVisible(), false, 'the prompt goes once SMPL-H is loaded');
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), n, 'the motion is kept');
    assert.deepEqual((await page.evaluate(() => window.__multiact.timeline())).segments.map((s) => s.label), pick);
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 40);
    const after = await canvasShot(app, page, 'official-smplh-body');
    const ds = diffPixels(before, after, box);
    t.diagnostic(`body swap CC0 (${cc0} vertices) -> synthetic SMPL-H (${N}): ${ds.changed} canvas pixels changed`);
    assert.ok(ds.changed > 500, `only ${ds.changed} pixels changed when the body was replaced`);
    keep('official-smplh-body');
    await page.evaluate(() => window.__multiact.viewer.play());
    await page.waitForTimeout(500);
    const moving = await canvasShot(app, page, 'official-smplh-playing');
    assert.ok(diffPixels(after, moving, box).changed > 100, 'the SMPL-H body plays the motion');

    // --- Wrong files: named problem, body unchanged.
    const missing = Buffer.from(npy.writeNpz(smplhArrays(rest, { omit: 'J_regressor' }).arrays));
    await page.locator('#smplh-file').setInputFiles({ name: 'no_regressor.npz', mimeType: 'application/octet-stream', buffer: missing });
    await page.waitForFunction(() => window.__multiact.smplhMessage().error, null, { timeout: 10_000 });
    let bad = await page.evaluate(() => window.__multiact.smplhMessage());
    assert.match(bad.text, /no_regressor\.npz/);
    assert.match(bad.text, /missing key "J_regressor"/);
    assert.match(bad.text, /body is unchanged/);
    assert.equal(await page.evaluate(() => window.__multiact.bodyVertices()), N);
    await app.screenshot(page, 'official-bad-smplh');
    keep('official-bad-smplh');
    const wrongShape = Buffer.from(npy.writeNpz(smplhArrays(rest, { bad: 'weights' }).arrays));
    await page.locator('#smplh-file').setInputFiles({ name: 'wrong_shape.npz', mimeType: 'application/octet-stream', buffer: wrongShape });
    await page.waitForFunction(() => /wrong_shape/.test(window.__multiact.smplhMessage().text), null, { timeout: 10_000 });
    bad = await page.evaluate(() => window.__multiact.smplhMessage());
    assert.match(bad.text, /"weights" has shape \(312, 40\), expected \(312, 52\)/);
    await page.locator('#smplh-file').setInputFiles({ name: 'text.npz', mimeType: 'application/octet-stream', buffer: Buffer.from('not a zip') });
    await page.waitForFunction(() => /text\.npz/.test(window.__multiact.smplhMessage().text), null, { timeout: 10_000 });
    assert.match((await page.evaluate(() => window.__multiact.smplhMessage())).text, /zip/);
    assert.equal(await page.evaluate(() => window.__multiact.bodyVertices()), N);
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), n);
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('keep on this device: the SMPL-H file survives a reload only when ticked; Forget deletes it', async () => {
    const { page } = await openFresh(app, '?model=official');
    const rest = await page.evaluate(() => Array.from(window.__multiact.viewer.body.restJoints));
    const cc0 = await page.evaluate(() => window.__multiact.bodyVertices());
    const { arrays, N } = smplhArrays(rest, { seed: 3 });
    const bytes = Buffer.from(npy.writeNpz(arrays));
    // Not ticked: nothing is kept.
    await page.locator('#smplh-file').setInputFiles({ name: 'a.npz', mimeType: 'application/octet-stream', buffer: bytes });
    await page.waitForFunction((k) => window.__multiact.bodyVertices() === k, N, { timeout: 30_000 });
    await page.reload({ waitUntil: 'load' });
    await hookReady(page);
    assert.equal(await page.evaluate(() => window.__multiact.bodyVertices()), cc0, 'not kept without the tick');
    // Ticked: kept across a reload.
    await page.locator('.smplh-keep-box').check();
    await page.locator('#smplh-file').setInputFiles({ name: 'kept.npz', mimeType: 'application/octet-stream', buffer: bytes });
    await page.waitForFunction(() => /Kept on this device/.test(window.__multiact.smplhMessage().text), null, { timeout: 30_000 });
    await page.reload({ waitUntil: 'load' });
    await hookReady(page);
    await page.waitForFunction((k) => window.__multiact.bodyVertices() === k, N, { timeout: 30_000 });
    assert.match((await page.evaluate(() => window.__multiact.smplhMessage())).text, /kept\.npz.*kept on this device/);
    assert.equal(await page.locator('.smplh-keep-box').isChecked(), true);
    await app.screenshot(page, 'official-smplh-kept');
    await page.locator('.smplh-forget').click();
    await page.waitForFunction((k) => window.__multiact.bodyVertices() === k, cc0, { timeout: 10_000 });
    await page.reload({ waitUntil: 'load' });
    await hookReady(page);
    await page.waitForTimeout(300);
    assert.equal(await page.evaluate(() => window.__multiact.bodyVertices()), cc0, 'forgotten');
    await page.close();
  });

  it('an unknown ?model= says so and opens the default bundle with the timeline of the link', async () => {
    const { page } = await openFresh(app);
    const defId = await page.evaluate(() => window.__multiact.modelId());
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await drag(page, labels[0]);
    await drag(page, labels[1]);
    await page.waitForFunction(() => window.__multiact.timeline().segments.length === 2);
    const u = new URL(await page.evaluate(() => window.__multiact.shareUrl()));
    u.searchParams.set('model', 'nosuchmodel');
    await page.goto(u.toString(), { waitUntil: 'load' });
    await hookReady(page);
    await hookReady(page, 'appReady');
    await page.waitForFunction(() => document.querySelectorAll('.palette-chip').length > 0);
    assert.equal(await page.evaluate(() => window.__multiact.modelId()), defId);
    const mm = await page.evaluate(() => window.__multiact.modelMessage());
    assert.equal(mm.error, true);
    assert.match(mm.text, /unknown model "nosuchmodel"/);
    assert.match(mm.text, /opened the default model instead/);
    assert.match((await page.evaluate(() => window.__multiact.status())).text, /unknown model "nosuchmodel"/);
    assert.deepEqual((await page.evaluate(() => window.__multiact.timeline())).segments.map((s) => s.label), labels.slice(0, 2));
    assert.doesNotMatch(page.url(), /model=/, 'the bad parameter leaves the address bar');
    await app.screenshot(page, 'official-unknown-model');
    keep('official-unknown-model');
    await page.close();
  });

  it('opens the model from local files (manifest.json + macvae.onnx) in place and generates', async (t) => {
    const { page, errors } = await openFresh(app);
    const files = ['manifest.json', 'macvae.onnx'].map((f) => ({ name: f, mimeType: 'application/octet-stream', buffer: fs.readFileSync(path.join(FIXTURE, f)) }));
    // Only the manifest: says what is missing, the current model keeps running.
    const defId = await page.evaluate(() => window.__multiact.modelId());
    await page.locator('#model-files').setInputFiles([files[0]]);
    await page.waitForFunction(() => window.__multiact.modelMessage().error, null, { timeout: 10_000 });
    assert.match((await page.evaluate(() => window.__multiact.modelMessage())).text, /names "macvae.onnx", not among the picked files/);
    assert.equal(await page.evaluate(() => window.__multiact.modelId()), defId);
    await page.locator('#model-files').setInputFiles(files);
    await page.waitForFunction(() => window.__multiact.modelId() === 'multiact-official', null, { timeout: 30_000 });
    await hookReady(page, 'appReady');
    await page.waitForFunction(() => document.querySelectorAll('.palette-chip').length === 53, null, { timeout: 30_000 });
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    for (const l of [labels[5], labels[6], labels[7]]) await drag(page, l);
    const ms = await waitGenerated(page, 3, 300_000);
    assert.ok(await page.evaluate(() => window.__multiact.numFrames()) > 0);
    assert.notEqual((await page.evaluate(() => window.__multiact.genStatus())).kind, 'error');
    assert.match((await page.evaluate(() => window.__multiact.modelMessage())).text, /not uploaded/);
    t.diagnostic(`local files: 3 steps in ${ms} ms`);
    await app.screenshot(page, 'official-local-files');
    keep('official-local-files');
    assert.deepEqual(errors, []);
    await page.close();
  });
});
