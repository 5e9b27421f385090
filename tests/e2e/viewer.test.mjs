/**
 * The first page, end to end, on the built bundle: the body is drawn, a dropped AMASS npz plays,
 * a malformed file shows a visible error and leaves the playing motion alone.
 * Run: npm run test:e2e   (node --test tests/e2e/)
 */
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { decodePng, diffPixels, drawnAfter, dropFile, ROOT, startApp } from './harness.mjs';

const FIXTURE = path.join(ROOT, 'tests/fixtures/amass_walk_30fps.npz');

/**
 * The frame counter sampled every 50 ms for 0.4 s inside the page. Not two reads 0.4 s apart: the
 * fixture loops every 1.5 s, and under CI load a read-to-read gap near 1.5 s reads the same frame
 * twice while it plays.
 */
function sampleFrames(page) {
  return page.evaluate(async () => {
    const out = [];
    for (let i = 0; i < 9; i++) { out.push(window.__multiact.frame()); await new Promise((r) => setTimeout(r, 50)); }
    return out;
  });
}

describe('viewer page', { timeout: 360_000 }, () => {
  let app;
  before(async () => { app = await startApp(); });
  after(async () => { await app?.close(); });

  it('draws the body in its rest pose with no console errors', async (t) => {
    const { page, errors } = await app.open('?demo=0'); // (the body in its rest pose: no demo timeline)
    const drawn = await drawnAfter(page);
    const box = await page.evaluate(() => window.__multiact.bodyScreenBox());
    assert.ok(box && box.width > 20 && box.height > 60, `body screen box too small: ${JSON.stringify(box)}`);
    const canvas = await page.locator('canvas.viewer-canvas').boundingBox();
    const rect = { x: box.x + canvas.x, y: box.y + canvas.y, width: box.width, height: box.height };
    const shown = decodePng(await app.screenshot(page, 'rest-pose'));
    await page.evaluate(() => window.__multiact.setBodyVisible(false));
    await drawnAfter(page, drawn);
    const hidden = decodePng(await app.screenshot(page, 'rest-pose-hidden'));
    await page.evaluate(() => window.__multiact.setBodyVisible(true));
    const d = diffPixels(shown, hidden, rect);
    t.diagnostic(`body box ${Math.round(rect.width)}x${Math.round(rect.height)} px: ${d.changed} of ${d.total} pixels (${(100 * d.changed / d.total).toFixed(1)}%) change when the body is hidden`);
    // The body must cover a real share of the box around its joints (a T-pose is mostly empty space
    // between the arms; measured with the MakeHuman body: see the report).
    assert.ok(d.changed > 0.05 * d.total, `only ${d.changed} of ${d.total} pixels in the body box change when the body is hidden`);
    const status = await page.evaluate(() => window.__multiact.status());
    assert.equal(status.error, false, status.text);
    assert.match(status.text, /rest pose/);
    assert.deepEqual(errors, []);
  });

  it('plays a dropped AMASS npz; garbage shows an error and the motion keeps playing', async (t) => {
    const { page, errors } = await app.open('?demo=0'); // (the body in its rest pose: no demo timeline)
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), 0);
    await dropFile(page, '#stage', fs.readFileSync(FIXTURE), 'walk.npz');
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: 10_000 });
    const n = await page.evaluate(() => window.__multiact.numFrames());
    // 45 frames at 30 fps = 1.5 s; at 20 fps that is 30 frames (give or take the resampler's end rule).
    assert.ok(Math.abs(n - 30) <= 1, `resampled to ${n} frames, expected about 30`);
    const status = await page.evaluate(() => window.__multiact.status());
    assert.equal(status.error, false, status.text);
    assert.match(status.text, /walk\.npz/);

    const a = decodePng(await app.screenshot(page, 'dropped-a'));
    const seen = await sampleFrames(page);
    const b = decodePng(await app.screenshot(page, 'dropped-b'));
    assert.ok(new Set(seen).size > 1, `the frame counter did not move: ${seen.join(' ')}`);
    const moved = diffPixels(a, b);
    t.diagnostic(`resampled ${n} frames; frames over 0.4 s: ${seen.join(' ')}; ${moved.changed} pixels changed`);
    assert.ok(moved.changed > 500, `only ${moved.changed} pixels changed while playing`);

    await dropFile(page, '#stage', Buffer.from('this is not an npz file, just text'), 'garbage.npz');
    await page.waitForFunction(() => window.__multiact.status().error, null, { timeout: 5_000 });
    const err = await page.evaluate(() => window.__multiact.status());
    assert.match(err.text, /garbage\.npz/);
    assert.match(err.text, /npy|npz|zip/i, `the message should name the parser at fault: ${err.text}`);
    const visible = await page.locator('#gen-status').isVisible();
    assert.ok(visible, 'the status element is not visible');
    assert.equal(await page.locator('#gen-status .status-main').getAttribute('role'), 'status');
    await app.screenshot(page, 'dropped-garbage');
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), n, 'the garbage replaced the motion');
    const later = await sampleFrames(page);
    assert.ok(await page.evaluate(() => window.__multiact.playing()), 'playback stopped after the bad file');
    assert.ok(new Set(later).size > 1, `the previous motion stopped playing: ${later.join(' ')}`);
    t.diagnostic(`after garbage: "${err.text}"; frames over 0.4 s: ${later.join(' ')}`);
    assert.deepEqual(errors, []);
  });

  it('keyboard, scrub bar and appendFrames drive playback without restarting it', async (t) => {
    const { page, errors } = await app.open('?demo=0'); // (the body in its rest pose: no demo timeline)
    await dropFile(page, '#stage', fs.readFileSync(FIXTURE), 'walk.npz');
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: 10_000 });
    await page.locator('canvas.viewer-canvas').focus();
    await page.keyboard.press('Space');
    assert.equal(await page.evaluate(() => window.__multiact.playing()), false, 'Space did not pause');
    const p0 = await page.evaluate(() => window.__multiact.frame());
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('ArrowRight');
    const p1 = await page.evaluate(() => window.__multiact.frame());
    const n = await page.evaluate(() => window.__multiact.numFrames());
    assert.equal(p1, (p0 + 2) % n, `ArrowRight x2 moved ${p0} -> ${p1}`);
    await page.keyboard.press('ArrowLeft');
    assert.equal(await page.evaluate(() => window.__multiact.frame()), (p0 + 1) % n);
    await page.locator('.pc-scrub').fill('17');
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 17, 'the scrub bar did not seek');
    assert.match(await page.locator('.pc-readout').textContent(), /^0\.85 \/ 1\.50 s$/); // seconds on screen
    assert.equal(await page.locator('.pc-readout').getAttribute('title'), 'frame 18 of 30'); // the frame in the tooltip
    await page.keyboard.press('Space');
    assert.equal(await page.evaluate(() => window.__multiact.playing()), true, 'Space did not resume');

    // Growing motion: no loop, append while playing; the clock keeps its place and plays on.
    const r = await page.evaluate(async () => {
      const v = window.__multiact.viewer;
      v.loop = false;
      v.seek(5);
      const before = v.frame;
      v.appendFrames(v.frames.slice());
      const after = v.frame;
      await new Promise((res) => setTimeout(res, 600));
      return { before, after, later: v.frame, numFrames: v.numFrames, playing: v.playing };
    });
    t.diagnostic(`append: frame ${r.before} -> ${r.after} at append, ${r.later} 0.6 s later, ${r.numFrames} frames`);
    assert.equal(r.numFrames, 2 * n);
    assert.equal(r.after, r.before, 'appendFrames moved the clock');
    assert.ok(r.later > r.after && r.playing, 'playback did not continue after appendFrames');

    // The file button plays a picked file, replacing the grown motion.
    await page.locator('#motion-file').setInputFiles(FIXTURE);
    await page.waitForFunction((m) => window.__multiact.numFrames() !== m, 2 * n, { timeout: 10_000 });
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), n);
    assert.match((await page.evaluate(() => window.__multiact.status())).text, /amass_walk_30fps\.npz/);
    assert.deepEqual(errors, []);
  });

  it('camera buttons and keys, frame-step buttons, the software-rendering hint and its Full quality', async (t) => {
    const { page, errors } = await app.open('?demo=0');
    await dropFile(page, '#stage', fs.readFileSync(FIXTURE), 'walk.npz');
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: 10_000 });
    // paused and not following, so that the camera moves only when a view is asked for
    await page.evaluate(() => { const v = window.__multiact.viewer; v.pause(); v.follow = false; });
    /** Camera offset from its orbit target, as a unit vector, and its length. */
    const offset = () => page.evaluate(() => {
      const { position: p, target: q } = window.__multiact.camera();
      const d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
      const n = Math.hypot(...d);
      return { dir: d.map((x) => x / n), len: n };
    });
    const near = (a, b, eps = 0.02) => a.every((x, i) => Math.abs(x - b[i]) < eps);
    const start = await offset();
    // three.js Y up: the body faces +Z; the side view looks from +X; the top one from +Y
    const want = { front: [0, 0.05, 1], side: [1, 0.05, 0], top: [0, 1, 0] };
    for (const [view, dir] of Object.entries(want)) {
      await page.locator(`.cam-${view}`).click();
      await page.waitForTimeout(100);
      const o = await offset();
      const unit = dir.map((x) => x / Math.hypot(...dir));
      t.diagnostic(`${view}: camera offset ${o.dir.map((x) => x.toFixed(3)).join(', ')} (${o.len.toFixed(2)} m)`);
      assert.ok(near(o.dir, unit, 0.05), `the ${view} button left the camera looking along ${o.dir}`);
    }
    await page.locator('.cam-reset').click();
    await page.waitForTimeout(100);
    const reset = await offset();
    assert.ok(near(reset.dir, start.dir, 0.01) && Math.abs(reset.len - start.len) < 0.01, `reset did not bring back the first framing: ${JSON.stringify({ start, reset })}`);
    // the keys: 1 front, 3 side, 7 top, 0 reset (focus on the view)
    await page.locator('canvas.viewer-canvas').focus();
    await page.keyboard.press('7');
    assert.ok((await offset()).dir[1] > 0.99, 'key 7 is not the top view');
    await page.keyboard.press('1');
    assert.ok(near((await offset()).dir, want.front.map((x) => x / Math.hypot(...want.front)), 0.05), 'key 1 is not the front view');
    await page.keyboard.press('0');
    assert.ok(near((await offset()).dir, start.dir, 0.01), 'key 0 did not reset the camera');
    // the camera buttons are one Tab stop: the arrows move within, and step no frame
    const f0 = await page.evaluate(() => window.__multiact.frame());
    await page.locator('.cam-reset').focus();
    await page.keyboard.press('ArrowRight');
    assert.equal(await page.evaluate(() => document.activeElement.className), 'cam-btn cam-front');
    assert.equal(await page.evaluate(() => window.__multiact.frame()), f0, 'an arrow in the camera toolbar stepped a frame');
    assert.equal(await page.$$eval('.camera-controls button[tabindex="0"]', (e) => e.length), 1);

    // frame-step buttons: exactly one frame each way, paused
    await page.evaluate(() => { window.__multiact.viewer.pause(); window.__multiact.viewer.seek(12); });
    await page.locator('.pc-next').click();
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 13, 'next frame');
    assert.equal(await page.locator('.pc-readout').getAttribute('title'), 'frame 14 of 30');
    await page.locator('.pc-prev').click();
    await page.locator('.pc-prev').click();
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 11, 'previous frame x2');
    await page.locator('.pc-next').click({ modifiers: ['Shift'] });
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 21, 'Shift: 10 frames');
    await page.evaluate(() => window.__multiact.viewer.play());
    await page.locator('.pc-prev').click();
    assert.equal(await page.evaluate(() => window.__multiact.playing()), false, 'a frame step pauses');

    // Headless Chromium draws with SwiftShader: the hint says so, and the view stays cheap until asked.
    const r = await page.evaluate(() => window.__multiact.rendering());
    t.diagnostic(`renderer: ${r.renderer}`);
    assert.equal(r.software, true, `headless Chromium's renderer "${r.renderer}" was not taken for software`);
    await page.evaluate(() => window.__multiact.viewer.play());
    await page.waitForFunction(() => /^Software rendering · \d+ fps$/.test(document.querySelector('.view-stats-text')?.textContent ?? ''), null, { timeout: 5_000 });
    t.diagnostic(`readout: ${await page.locator('.view-stats-text').textContent()}`);
    assert.ok(await page.locator('.view-stats').isVisible());
    assert.equal(await page.evaluate(() => window.__multiact.viewer.isEnhanced), false, 'the software view enhanced by itself');
    await page.locator('.view-full').click();
    await page.waitForFunction(() => window.__multiact.viewer.isEnhanced, null, { timeout: 90_000 });
    await page.waitForFunction(() => document.querySelector('.view-full').hidden, null, { timeout: 10_000 });
    assert.deepEqual(errors, []);
  });
});
