/**
 * Export then import: NPZ (played back through the page's npz drop), BVH and GLB downloads;
 * a corrupt model file shows what failed and keeps the timeline.
 */
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { after, before, describe, it } from 'node:test';
import { dropFile, hookReady, startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

/** The rotation a raw 6D stands for (Gram-Schmidt, as the viewer and the exporters read it). */
function gs(a, o) {
  const n1 = Math.hypot(a[o], a[o + 1], a[o + 2]);
  const b1 = [a[o] / n1, a[o + 1] / n1, a[o + 2] / n1];
  const d = b1[0] * a[o + 3] + b1[1] * a[o + 4] + b1[2] * a[o + 5];
  const c = [a[o + 3] - d * b1[0], a[o + 4] - d * b1[1], a[o + 5] - d * b1[2]];
  const n2 = Math.hypot(...c);
  return [...b1, c[0] / n2, c[1] / n2, c[2] / n2];
}

/** Largest difference between two motions as rotations (6D after Gram-Schmidt) and translations. */
function motionDiff(a, b) {
  let m = 0;
  for (let f = 0; f < a.length / 315; f++) {
    for (let k = 0; k < 52; k++) {
      const x = gs(a, f * 315 + 6 * k), y = gs(b, f * 315 + 6 * k);
      for (let i = 0; i < 6; i++) m = Math.max(m, Math.abs(x[i] - y[i]));
    }
    for (let i = 312; i < 315; i++) m = Math.max(m, Math.abs(a[f * 315 + i] - b[f * 315 + i]));
  }
  return m;
}

async function download(page, selector) {
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60_000 }), page.locator(selector).click()]);
  const p = await dl.path();
  return { name: dl.suggestedFilename(), bytes: fs.readFileSync(p) };
}

describe('export and errors', { timeout: 400_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('exports NPZ (imports back to the same frames), BVH and GLB', async (t) => {
    const { page, errors } = await openFresh(app);
    await page.locator('.palette-chip').nth(0).focus();
    await page.keyboard.press('Enter');
    await page.locator('.palette-chip').nth(3).focus();
    await page.keyboard.press('Enter');
    await waitGenerated(page, 2);
    const gen = await page.evaluate(() => window.__multiact.frames());
    const n = gen.length / 315;

    const npz = await download(page, '.tb-npz');
    assert.match(npz.name, /\.npz$/);
    const bvh = await download(page, '.tb-bvh');
    const text = bvh.bytes.toString('utf8');
    assert.match(text, /^HIERARCHY\nROOT pelvis/);
    assert.match(text, new RegExp(`\\nFrames: ${n}\\nFrame Time: 0.05\\n`));
    assert.equal(text.trim().split('\n').length, text.split('MOTION')[0].split('\n').length + 2 + n);
    const glb = await download(page, '.tb-glb');
    assert.equal(glb.bytes.subarray(0, 4).toString('latin1'), 'glTF');
    const jsonLen = glb.bytes.readUInt32LE(12);
    const gltf = JSON.parse(glb.bytes.subarray(20, 20 + jsonLen).toString('utf8'));
    assert.equal(gltf.skins?.length, 1);
    assert.equal(gltf.skins[0].joints.length, 52);
    assert.equal(gltf.animations?.length, 1);
    assert.equal(gltf.animations[0].channels.length, 53, '52 rotations + root translation');
    t.diagnostic(`${n} frames: npz ${npz.bytes.length} B, bvh ${bvh.bytes.length} B, glb ${glb.bytes.length} B`);

    await dropFile(page, '#stage', npz.bytes, npz.name);
    await page.waitForFunction((f) => /Playing/.test(window.__multiact.status().text) && window.__multiact.numFrames() === f, n, { timeout: 10_000 });
    const back = await page.evaluate(() => window.__multiact.frames());
    assert.equal(back.length, gen.length);
    const maxDiff = motionDiff(back, gen);
    t.diagnostic(`npz round trip: max |imported - generated| = ${maxDiff.toExponential(2)}`);
    assert.ok(maxDiff < 1e-4, `imported frames differ by ${maxDiff}`);
    await app.screenshot(page, 'app-exported-imported');
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a corrupt model file shows what failed; the timeline from the link is kept', async () => {
    // A link made on a clean page first.
    const { page: p0 } = await openFresh(app);
    await p0.locator('.palette-chip').nth(1).focus();
    await p0.keyboard.press('Enter');
    await waitGenerated(p0, 1);
    const hash = new URL(await p0.evaluate(() => window.__multiact.shareUrl())).hash;
    await p0.close();

    // The route is in place before the page's first request (the worker fetches the models early).
    const fresh = await app.newPage();
    await fresh.route('**/models/macvae.onnx', async (route) => {
      const res = await route.fetch();
      const body = Buffer.from(await res.body());
      body[body.length >> 1] ^= 0xff;
      await route.fulfill({ response: res, body });
    });
    const { page } = await app.open(hash, { page: fresh, waitReady: false });
    await hookReady(page, 'appReady');
    await page.waitForFunction(() => window.__multiact.genStatus().kind === 'error', null, { timeout: 60_000 });
    const st = await page.evaluate(() => window.__multiact.genStatus());
    assert.match(st.text, /macvae\.onnx is corrupt: sha256/);
    assert.equal(await page.evaluate(() => window.__multiact.timeline().segments.length), 1, 'the timeline survives');
    assert.ok(await page.locator('.status-retry').isVisible(), 'a Retry button is offered');
    await app.screenshot(page, 'app-corrupt-model');
    await page.close();
  });

  it('a worker that dies mid-sequence is restarted; the step is retried and the sequence completes', async (t) => {
    const { page, errors } = await openFresh(app);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await page.locator('.palette-chip').nth(0).focus();
    await page.keyboard.press('Enter');
    await waitGenerated(page, 1);
    // Add two chips and, while step 2 is in the worker, kill it the way a crash does
    // (terminate + an error event).
    await page.evaluate(async (ls) => {
      const a = window.__multiact.app;
      a.insert(ls[1], 1);
      a.insert(ls[2], 2);
      // Until the step request is in the worker (the first MACVAE step of a page first waits for the
      // first motion to be on screen).
      for (const t0 = performance.now(); a.client.pending.size === 0 && performance.now() - t0 < 10_000;) {
        await new Promise((r) => setTimeout(r, 1));
      }
      a.client.worker.terminate();
      a.client.worker.onerror(new ErrorEvent('error', { message: 'RuntimeError: simulated crash' }));
    }, labels);
    await waitGenerated(page, 3);
    const restarts = await page.evaluate(() => window.__multiact.app.client.restarts);
    const msg = await page.evaluate(() => window.__multiact.genStatus().notice);
    const tl = await page.evaluate(() => window.__multiact.timeline().segments.map((s) => s.label));
    assert.deepEqual(tl, labels.slice(0, 3));
    assert.deepEqual(Object.values(await page.evaluate(() => window.__multiact.states())), ['ready', 'ready', 'ready']);
    t.diagnostic(`restarts after the crash: ${restarts}; message: ${msg}`);
    assert.equal(restarts, 1);
    assert.match(msg, /generator worker crashed: RuntimeError: simulated crash; restarted it and retrying the step/);
    assert.deepEqual(errors, []);
  });
});
