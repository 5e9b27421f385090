/**
 * The timeline app end to end on the built page with the bundle in public/models:
 * drag three chips -> frames are generated and the picture moves; reorder + undo; a share link
 * replays the same frames; a bad link explains itself. Run: node --test tests/e2e/app.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { decodePng, diffPixels, frames, startApp, waitMs } from './harness.mjs';
import { appReady, dragChip, openFresh, reorderChip, waitGenerated } from './appHelpers.mjs';

describe('timeline app', { timeout: waitMs(400_000) }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  let shared = null; // { url, frames } from the first test, replayed by the share-link test

  it('drag three chips: steps are generated in order and the body moves', async (t) => {
    const { page, errors } = await openFresh(app);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    assert.ok(labels.length >= 3, `palette has ${labels.length} labels`);
    const pick = [labels[0], labels[Math.min(4, labels.length - 1)], labels[2]];
    await dragChip(page, pick[0]);
    // The body moves as soon as step 1 exists, before the others are dropped.
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: waitMs(60_000) });
    await dragChip(page, pick[1]);
    await dragChip(page, pick[2]);
    const ms = await waitGenerated(page, 3);
    const tl = await page.evaluate(() => window.__multiact.timeline());
    assert.deepEqual(tl.segments.map((s) => s.label), pick);
    const states = await page.evaluate(() => window.__multiact.states());
    assert.deepEqual(Object.values(states), ['ready', 'ready', 'ready']);
    const n = await page.evaluate(() => window.__multiact.numFrames());
    const planned = await page.evaluate(() => {
      const s = window.__multiact.app; return s.timeline.segments.reduce((a, g, i) => a + g.duration + (i === 0 && s.manifest.models.some((m) => m.kind === 'actor') ? 0 : (g.transition ?? s.manifest.defaultLengths[g.label].transition)), 0);
    });
    assert.equal(n, planned, 'frames = actions + transitions');
    const gen = await page.evaluate(() => window.__multiact.genStatus());
    assert.notEqual(gen.kind, 'error', gen.text);
    const times = await page.evaluate(() => window.__multiact.app.stepTimes);
    t.diagnostic(`3 steps generated within ${ms} ms after the last drop; step times ${times.map((x) => x.toFixed(0)).join(', ')} ms; ${n} frames`);

    await page.evaluate(() => { const v = window.__multiact.viewer; v.seek(0); v.play(); });
    await frames(page, 2);
    const box = await page.locator('canvas.viewer-canvas').boundingBox();
    const a = decodePng(await app.screenshot(page, 'app-three-chips-a'));
    await page.waitForTimeout(700);
    const b = decodePng(await app.screenshot(page, 'app-three-chips-b'));
    const d = diffPixels(a, b, box);
    t.diagnostic(`${d.changed} of ${d.total} canvas pixels changed in 0.7 s of playback`);
    assert.ok(d.changed > 300, `only ${d.changed} pixels changed while playing`);
    shared = { url: await page.evaluate(() => window.__multiact.shareUrl()), frames: await page.evaluate(() => window.__multiact.frames()) };
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('reorder by dragging, then undo restores order and frames (from the cache)', async () => {
    const { page, errors } = await openFresh(app);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    for (const l of labels.slice(0, 3)) await dragChip(page, l);
    await waitGenerated(page, 3);
    const before = await page.evaluate(() => window.__multiact.frames());
    await reorderChip(page, 2, 0);
    await page.waitForFunction((l) => window.__multiact.timeline().segments[0].label === l, labels[2], { timeout: 10_000 });
    await waitGenerated(page, 3);
    const moved = await page.evaluate(() => window.__multiact.timeline().segments.map((s) => s.label));
    assert.deepEqual(moved, [labels[2], labels[0], labels[1]]);
    await app.screenshot(page, 'app-reordered');
    await page.locator('.tb-undo').click();
    await waitGenerated(page, 3);
    assert.deepEqual(await page.evaluate(() => window.__multiact.timeline().segments.map((s) => s.label)), labels.slice(0, 3));
    const after = await page.evaluate(() => window.__multiact.frames());
    assert.equal(after.length, before.length);
    assert.deepEqual(after, before, 'undo gives back the same frames');
    // Keyboard redo, then keyboard undo again.
    await page.locator('body').click({ position: { x: 5, y: 790 } });
    await page.keyboard.press('Control+Shift+Z');
    assert.equal(await page.evaluate(() => window.__multiact.timeline().segments[0].label), labels[2]);
    await page.keyboard.press('Control+Z');
    assert.equal(await page.evaluate(() => window.__multiact.timeline().segments[0].label), labels[0]);
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a share link replays identical frames in a fresh page', async (t) => {
    assert.ok(shared, 'needs the first test');
    const hash = new URL(shared.url).hash;
    const page0 = await app.newPage();
    // Progressive drawing: until enhance(), half the pixel ratio; after it, the full one. Sampled
    // every display frame from the moment the page's code has run.
    await page0.addInitScript(() => {
      const samples = (window.__viewSamples = []);
      const poll = () => {
        const v = window.__multiact?.viewer;
        if (v) samples.push([v.isEnhanced, v.renderer.getPixelRatio(), v.numFrames]);
        if (!v?.isEnhanced) requestAnimationFrame(poll);
      };
      requestAnimationFrame(poll);
    });
    const { page, errors } = await app.open(hash, { page: page0 });
    await appReady(page);
    const tl = await page.evaluate(() => window.__multiact.timeline());
    await waitGenerated(page, tl.segments.length);
    // The first MACVAE step waited for the first motion frames: they have been on screen.
    await page.evaluate(() => window.__multiact.viewer.motionPresented(30_000));
    // With a GPU the viewer enhances by itself; with software WebGL (headless Chromium's
    // SwiftShader) it stays cheap until the hint's "Full quality" is pressed.
    if (await page.evaluate(() => window.__multiact.rendering().software)) {
      await page.waitForTimeout(1500);
      assert.equal(await page.evaluate(() => window.__multiact.viewer.isEnhanced), false, 'software WebGL: enhanced without being asked');
      await page.locator('.view-full').click();
    }
    await page.waitForFunction(() => window.__multiact.viewer.isEnhanced, null, { timeout: waitMs(90_000) });
    const { samples, full, width, css, ratio } = await page.evaluate(() => {
      const r = window.__multiact.viewer.renderer;
      return { samples: window.__viewSamples, full: Math.min(window.devicePixelRatio || 1, 2), width: r.domElement.width, css: r.domElement.clientWidth, ratio: r.getPixelRatio() };
    });
    const before = samples.filter(([enhanced]) => !enhanced);
    t.diagnostic(`${before.length} display frames before enhance(), ${before.filter((x) => x[2] > 0).length} of them with motion`);
    assert.ok(before.length > 0, 'the viewer was enhanced before the page\'s first display frame');
    for (const [, r] of before) assert.equal(r, full / 2, `a first frame drawn at pixel ratio ${r}, not ${full / 2}`);
    assert.equal(ratio, full);
    assert.equal(width, Math.round(css * full), 'the canvas is drawn at the full pixel ratio after enhance()');
    const got = await page.evaluate(() => window.__multiact.frames());
    t.diagnostic(`link ${hash.length} chars; ${got.length / 315} frames`);
    assert.equal(got.length, shared.frames.length);
    assert.deepEqual(got, shared.frames, 'the shared link gives bit-identical frames');
    assert.deepEqual(errors, []);
    await page.close();
  });

  it('a bad link shows what was wrong and keeps the page working', async () => {
    const { page, errors } = await openFresh(app, '#v1.AQ1ub3QtYS1tb2RlbAF4eHh4eA!!<b>');
    const st = await page.evaluate(() => window.__multiact.genStatus());
    assert.match(st.notice, /share link: character .* is not base64url/);
    assert.match(st.notice, /cut short|damaged/);
    assert.ok(await page.locator('.status-notice').isVisible(), 'the notice is visible');
    assert.equal(await page.locator('#gen-status b').count(), 0, 'no markup from the link');
    await app.screenshot(page, 'app-bad-link');
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await dragChip(page, labels[1]);
    await waitGenerated(page, 1);
    assert.deepEqual(errors, []);
    await page.close();
  });
});
