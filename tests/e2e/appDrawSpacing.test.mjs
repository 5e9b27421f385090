/**
 * With software WebGL (this Chromium's SwiftShader) the page spaces its draws while the generator
 * works (App SOFTWARE_BUSY_DRAW_MS, Viewer.drawEveryMs): each draw there holds the main thread until
 * the CPU rasterizer has finished it, and the next step's result waited behind every one. Checks
 * that the spacing is on while steps are generated and off once all are, that no two draws while
 * generating come closer than it, and that the motion still plays (draws go on) while generating.
 * Run: node --test tests/e2e/appDrawSpacing.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { appReady, replaceWithLabels, waitGenerated } from './appHelpers.mjs';

describe('draw spacing with software WebGL', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('draws at most every 250 ms while generating, every frame once idle', async (t) => {
    const { page, errors } = await app.open('?demo=0');
    await appReady(page, 120_000);
    const info = await page.evaluate(() => window.__multiact.rendering());
    assert.equal(info.software, true, `this test needs software WebGL; the renderer is ${info.renderer}`);
    // a record of (time, drawCount, drawEveryMs, idle, numFrames) at every display frame
    await page.evaluate(() => {
      const v = window.__multiact.app.viewer;
      const log = (window.__drawLog = []);
      const tick = (ts) => { log.push([ts, v.drawCount, v.drawEveryMs, window.__multiact.idle(), v.numFrames]); if (log.length < 20000) requestAnimationFrame(tick); };
      requestAnimationFrame(tick);
    });
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await replaceWithLabels(page, Array.from({ length: 8 }, (_, i) => labels[i % labels.length]), 700);
    await waitGenerated(page, 8, 300_000);
    // enough idle display frames to count on (under load a frame took 70 ms, and 500 ms gave 7 of them)
    await page.waitForFunction(() => window.__drawLog.filter((r) => r[2] === 0 && r[3]).length >= 30, null, { timeout: 60_000 });
    const log = await page.evaluate(() => window.__drawLog);
    const drawsAt = (pred) => log.filter((r, i) => i > 0 && r[1] > log[i - 1][1] && pred(r, i)).map((r) => r[0]);
    // draws made while the spacing was on (the frame's own setting, and the one before it)
    const spaced = drawsAt((r, i) => r[2] > 0 && log[i - 1][2] > 0);
    // The motion's first draw is never put off (Viewer.drawEveryMs): the gap that ends on it is not a spaced one.
    const firstMotionDraw = drawsAt((r) => r[4] > 0)[0];
    const gaps = spaced.slice(1).map((x, i) => (x === firstMotionDraw ? Infinity : x - spaced[i]));
    const finite = gaps.filter(Number.isFinite);
    const busyMs = log.filter((r) => r[2] > 0).length ? log.filter((r) => r[2] > 0).at(-1)[0] - log.find((r) => r[2] > 0)[0] : 0;
    t.diagnostic(`spacing on for ${busyMs.toFixed(0)} ms; ${spaced.length} draws then, smallest gap ${finite.length ? Math.min(...finite).toFixed(0) : '-'} ms${spaced.includes(firstMotionDraw) ? ' (the motion\'s first draw, never put off, left out)' : ''}; setting seen ${[...new Set(log.map((r) => r[2]))].join(', ')}`);
    assert.ok(log.some((r) => r[2] === 250 && !r[3]), 'the spacing was never on while generating');
    assert.ok(spaced.length >= 2, `fewer than 2 draws while generating over ${busyMs.toFixed(0)} ms: the motion stopped playing`);
    // (a display frame is ~16.7 ms: a draw is due on the first one at or after 250 ms)
    assert.ok(finite.length >= 1, `no two spaced draws in a row while generating over ${busyMs.toFixed(0)} ms`);
    assert.ok(Math.min(...finite) >= 250 - 1, `two draws ${Math.min(...finite).toFixed(1)} ms apart while generating`);
    const last = log.at(-1);
    assert.equal(last[2], 0, 'the spacing stayed on after all steps were generated');
    assert.equal(last[3], true);
    // idle and playing: it draws on (nearly) every display frame again
    // (from the 5th idle frame on: a draw started while generating may still hold the first ones)
    const idleAt = log.map((r, i) => (r[2] === 0 && r[3] ? i : -1)).filter((i) => i >= 0).slice(4);
    const idleSet = new Set(idleAt);
    const idleDraws = drawsAt((r, i) => idleSet.has(i));
    const idleFrames = idleAt.length;
    t.diagnostic(`idle: ${idleDraws.length} draws in ${idleFrames} display frames`);
    assert.ok(idleDraws.length >= idleFrames * 0.5, `idle and playing, only ${idleDraws.length} draws in ${idleFrames} display frames`);
    assert.deepEqual(errors, []);
  });
});
