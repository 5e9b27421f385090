/**
 * Export through the dialog (GLB checked by the Khronos validator, BVH in metres at 30 fps, NPZ in
 * the AMASS layout read by numpy) and back (NPZ -> page -> NPZ); a user SMPL-H body under the same
 * rest-frame mapping; a corrupt model file shows what failed and keeps the timeline.
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
// @ts-expect-error no types
import validator from 'gltf-validator';
import { dropFile, hookReady, startApp } from './harness.mjs';
import { exportVia, glbJson, loadNpy, npzMaxDiff, numpyFk, smplhTestBody } from './exportHelpers.mjs';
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

describe('export and errors', { timeout: 600_000 }, () => {
  let app, npy;
  before(async () => { npy = await loadNpy(); app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('exports through the dialog: GLB (validator-clean, a clip per chip), BVH in metres at 30 fps, AMASS NPZ (upright on SMPL-H); NPZ -> page -> NPZ identical; choices remembered', async (t) => {
    const { page, errors } = await openFresh(app);
    for (const label of ['stand', 'walk']) {
      await page.locator(`.palette-chip[data-label="${label}"]`).focus();
      await page.keyboard.press('Enter');
    }
    await waitGenerated(page, 2);
    const gen = await page.evaluate(() => window.__multiact.frames());
    const n = gen.length / 315;
    const standEnd = await page.evaluate(() => window.__multiact.app.spans[0].end);

    // GLB, whole timeline, 20 fps
    const glb = await exportVia(page, { format: 'glb', fps: '20', range: 'all', root: 'keep' });
    assert.equal(glb.name, glb.shown, 'the dialog shows the name it writes');
    assert.equal(glb.name, `multiact_stand-walk_${n}f-20fps.glb`);
    const report = await validator.validateBytes(new Uint8Array(glb.bytes));
    t.diagnostic(`GLB ${glb.bytes.length} B: validator ${report.issues.numErrors} errors, ${report.issues.numWarnings} warnings, ${report.issues.numInfos} infos`);
    assert.equal(report.issues.numErrors, 0);
    assert.equal(report.issues.numWarnings, 0, JSON.stringify(report.issues.messages.slice(0, 3)));
    const gltf = glbJson(glb.bytes);
    assert.equal(gltf.scenes[0].name, 'MultiAct: stand, walk');
    assert.deepEqual(gltf.animations.map((a) => a.name), ['timeline', '1_stand', '2_walk']);
    assert.equal(gltf.animations[0].channels.length, 53, '52 rotations + root translation');

    // the selected chip only, in place
    await page.locator('.seg-chip').nth(1).click();
    const sel = await exportVia(page, { format: 'glb', range: 'selected', root: 'inPlace' });
    assert.match(sel.name, /^multiact_walk_chips2-2_\d+f-20fps_inplace\.glb$/);
    assert.deepEqual(glbJson(sel.bytes).animations.map((a) => a.name), ['selection', '2_walk']);

    // BVH in metres at 30 fps (slerp-resampled): human scale for Blender's default import
    const bvh = await exportVia(page, { format: 'bvh', fps: '30', range: 'all', root: 'keep', bvhUnits: 'm' });
    const text = bvh.bytes.toString('utf8');
    const m30 = Math.floor(((n - 1) / 20) * 30 + 1e-6) + 1;
    assert.equal(bvh.name, `multiact_stand-walk_${m30}f-30fps_m.bvh`);
    assert.match(text, /^HIERARCHY\nROOT pelvis/);
    assert.match(text, new RegExp(`\\nFrames: ${m30}\\nFrame Time: 0.03333\\n`));
    const rootY = Number(text.trim().split('\n').at(-m30).split(' ')[1]);
    t.diagnostic(`BVH (m): ${m30} frames at 30 fps, first frame pelvis height ${rootY} m`);
    assert.ok(rootY > 0.6 && rootY < 1.2, `pelvis height ${rootY} is not in metres`);

    // NPZ, 20 fps: the AMASS SMPL-H layout, upright on the reference SMPL-H skeleton
    const npz = await exportVia(page, { format: 'npz', fps: '20' });
    assert.equal(npz.name, `multiact_stand-walk_${n}f-20fps_smplh.npz`);
    const ref = await page.evaluate(() => window.__multiact.smplhReference());
    const fk = numpyFk(npz.bytes, ref);
    assert.deepEqual(fk.shapes, { poses: [n, 156], trans: [n, 3], betas: [16], gender: [], mocap_framerate: [], dmpls: [n, 8] });
    assert.equal(fk.gender, 'neutral');
    assert.equal(fk.mocap_framerate, 20);
    const standTilt = Math.max(...fk.root_tilt_deg.slice(0, standEnd));
    const spine = [3, 6, 9].map((j) => Math.max(...fk.local_angle_deg.slice(0, standEnd).map((a) => a[j])));
    t.diagnostic(`NPZ on SMPL-H: 'stand' frames 0..${standEnd}: root tilt at most ${standTilt.toFixed(1)} deg, spine1/2/3 bend at most ${spine.map((x) => x.toFixed(1)).join('/')} deg`);
    assert.ok(standTilt < 10, `the standing root tilts ${standTilt} deg`);

    // NPZ -> page -> NPZ
    await dropFile(page, '#stage', npz.bytes, npz.name);
    await page.waitForFunction((f) => /Playing/.test(window.__multiact.status().text) && window.__multiact.numFrames() === f, n, { timeout: 10_000 });
    const back = await page.evaluate(() => window.__multiact.frames());
    const maxDiff = motionDiff(back, gen);
    t.diagnostic(`npz import: max |imported - generated| = ${maxDiff.toExponential(2)}`);
    assert.ok(maxDiff < 1e-4, `imported frames differ by ${maxDiff}`);
    const again = await exportVia(page, { format: 'npz' });
    const rt = npzMaxDiff(npz.bytes, again.bytes, ['poses', 'trans', 'betas', 'dmpls', 'mocap_framerate']);
    t.diagnostic(`NPZ -> page -> NPZ: max |difference| = ${rt.toExponential(2)}`);
    assert.ok(rt < 1e-6, `re-exported NPZ differs by ${rt}`);
    await app.screenshot(page, 'app-exported-imported');

    // the choices are remembered (BVH units among them)
    await page.reload({ waitUntil: 'load' });
    await hookReady(page, 'appReady');
    await waitGenerated(page, 2);
    await page.locator('.tb-export').click();
    await page.locator('.export-dialog[open]').waitFor();
    assert.equal(await page.locator('.export-dialog input[name="bvhUnits"][value="m"]').isChecked(), true);
    assert.equal(await page.locator('.export-dialog input[name="format"][value="npz"]').isChecked(), true);
    await app.screenshot(page, 'app-export-dialog');
    await page.locator('.export-cancel').click();
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('Load SMPL-H: a user body plays the motion through the same rest-frame mapping as the NPZ, upright', async (t) => {
    const { page, errors } = await openFresh(app);
    await page.locator('.palette-chip[data-label="stand"]').focus();
    await page.keyboard.press('Enter');
    await waitGenerated(page, 1);
    // a fixed seed: a new chip's seed is random, and the lowest foot below varied by 1.5 cm across
    // runs (-0.036 to -0.051 m before the ground lift; see the bound below)
    await page.evaluate(() => {
      const m = window.__multiact, t = m.timeline();
      t.segments[0].seed = 7;
      m.app.edit({ kind: 'replace', timeline: t });
    });
    await waitGenerated(page, 1);
    const rest = await page.evaluate(() => window.__multiact.smplhReference(1.82)); // not the reference's 1.7 m
    await page.locator('#smplh-file').setInputFiles({ name: 'test_smplh.npz', mimeType: 'application/octet-stream', buffer: smplhTestBody(npy, rest) });
    await page.waitForFunction(() => /test_smplh/.test(window.__multiact.bodyName()), null, { timeout: 30_000 });
    const npz = await exportVia(page, { format: 'npz', fps: '20', range: 'all', root: 'keep' });
    const fk = numpyFk(npz.bytes, rest);
    const T = fk.joints.length;
    let worst = 0;
    for (const k of [0, Math.floor(T / 2), T - 1]) {
      const shown = await page.evaluate((f) => {
        const v = window.__multiact.viewer, sb = v.skinnedBody;
        sb.applyFrame(v.frames, f);
        sb.mesh.updateMatrixWorld(true);
        const p = sb.bones[0].position.clone(), out = [];
        for (let j = 0; j < 52; j++) { sb.jointPosition(j, p); out.push(p.x, p.y, p.z); }
        return out;
      }, k);
      for (let j = 0; j < 52; j++) for (let c = 0; c < 3; c++) worst = Math.max(worst, Math.abs(shown[3 * j + c] - fk.joints[k][j][c]));
    }
    const tilt = Math.max(...fk.root_tilt_deg);
    t.diagnostic(`SMPL-H test body (1.82 m): viewer joints vs numpy FK of its NPZ: max ${worst.toExponential(2)} m; root tilt at most ${tilt.toFixed(1)} deg`);
    assert.ok(worst < 1e-4, `viewer and NPZ disagree by ${worst} m`);
    assert.ok(tilt < 10);
    const minZ = Math.min(...fk.joints.map((fr) => Math.min(fr[10][2], fr[11][2])));
    t.diagnostic(`lowest foot joint ${minZ.toFixed(3)} m above the floor`);
    // finished (clean-up: ground) on the rig body, then mapped with the ground lift (restFrames.withGroundLift):
    // the SMPL-H feet stay on the floor. Measured on seed 7: +0.013 m with the lift, -0.029 m without it.
    assert.ok(minZ > -0.01 && minZ < 0.06, `the SMPL-H body's lowest foot joint is at ${minZ} m`);
    await app.screenshot(page, 'app-smplh-test-body');
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a corrupt model file shows what failed; the timeline from the link is kept, and so is a stored step', async (t) => {
    // A link made on a clean page first; its step goes to the step store.
    const { page: p0 } = await openFresh(app);
    await p0.locator('.palette-chip').nth(1).focus();
    await p0.keyboard.press('Enter');
    await waitGenerated(p0, 1);
    const hash = new URL(await p0.evaluate(() => window.__multiact.shareUrl())).hash;
    await p0.waitForTimeout(500); // (the store's put is not awaited)
    await p0.close();

    // ?stored=0: the step needs the model. With the stored step: the model's failure must stay shown
    // whether it comes before or after the stored step (and the idle message after it).
    for (const [query, stored] of [['?stored=0', 0], ['', 1]]) {
      // The route is in place before the page's first request (the worker fetches the models early).
      const fresh = await app.newPage();
      await fresh.route('**/models/macvae.onnx', async (route) => {
        const res = await route.fetch();
        const body = Buffer.from(await res.body());
        body[body.length >> 1] ^= 0xff;
        await route.fulfill({ response: res, body });
      });
      const { page } = await app.open(query + hash, { page: fresh, waitReady: false });
      await hookReady(page, 'appReady');
      await page.waitForFunction(() => window.__multiact.genStatus().kind === 'error', null, { timeout: 60_000 });
      if (stored) await page.waitForFunction(() => window.__multiact.idle(), null, { timeout: 60_000 });
      const st = await page.evaluate(() => window.__multiact.genStatus());
      const shown = await page.evaluate(() => window.__multiact.app.loop?.storedSteps ?? 0);
      t.diagnostic(`${query || 'stored'}: ${shown} stored step(s) shown; status ${st.kind}: ${st.text.slice(0, 90)}`);
      assert.equal(shown, stored, stored ? 'the stored step was not shown' : '?stored=0 showed a stored step');
      assert.equal(st.kind, 'error', 'the failure was hidden by a later message');
      assert.match(st.text, /macvae\.onnx is corrupt: sha256/);
      assert.equal(await page.evaluate(() => window.__multiact.timeline().segments.length), 1, 'the timeline survives');
      assert.ok(await page.locator('.status-retry').isVisible(), 'a Retry button is offered');
      if (!stored) await app.screenshot(page, 'app-corrupt-model');
      await page.close();
    }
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
