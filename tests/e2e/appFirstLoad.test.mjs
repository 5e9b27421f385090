/**
 * A first visit (no link, no autosave) at 1280 x 800: the demo timeline generates and plays, the
 * model note says what the model can and cannot do, and the layout holds still (the tagline is one
 * line, every palette chip shows, a share-link message does not push the view up). A cleared
 * timeline stays cleared on reload, and `?demo=0` opens empty.
 * Run: node --test tests/e2e/appFirstLoad.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { hookReady, startApp } from './harness.mjs';
import { appReady, openFresh, waitGenerated } from './appHelpers.mjs';

const labelsOf = (page) => page.evaluate(() => window.__multiact.timeline().segments.map((s) => s.label));

describe('first load', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('a fresh visit generates and plays the demo; the layout holds still', async (t) => {
    const { page, errors } = await app.open(); // a fresh browser profile: no autosave
    await appReady(page, 120_000);
    assert.deepEqual(await labelsOf(page), ['wave-right-hand', 'stand', 'bow'], 'the demo timeline');
    const note = await page.locator('.model-note').innerText();
    t.diagnostic(`note: ${note}`);
    assert.match(note, /Bandai-Namco.*gesture and walking clips.*guesses/);

    // it generates without a click, and plays
    await page.waitForFunction(() => window.__multiact.numFrames() > 0, null, { timeout: 180_000 });
    assert.equal(await page.evaluate(() => window.__multiact.playing()), true, 'the demo plays');
    const f0 = await page.evaluate(() => window.__multiact.frame());
    // (60 s: the viewer's full-quality shaders compile once the first frame is shown, which with
    // software WebGL under load stops the page for a while)
    await page.waitForFunction((f) => window.__multiact.frame() !== f, f0, { timeout: 60_000 });
    const wait = await waitGenerated(page, 3, 300_000);
    t.diagnostic(`all 3 demo steps generated ${wait} ms after the first frame was shown`);

    // layout: a one-line tagline; every palette chip inside the panel without scrolling
    const lines = await page.locator('.tagline').evaluate((e) => { const r = document.createRange(); r.selectNodeContents(e); return new Set([...r.getClientRects()].map((x) => Math.round(x.top))).size; });
    assert.equal(lines, 1, 'the tagline wraps');
    const pal = await page.evaluate(() => {
      const panel = document.querySelector('.palette-panel').getBoundingClientRect();
      const chips = [...document.querySelectorAll('.palette-chip')].map((c) => c.getBoundingClientRect());
      return { panelBottom: panel.bottom, panelRight: panel.right, lastBottom: Math.max(...chips.map((c) => c.bottom)), lastRight: Math.max(...chips.map((c) => c.right)) };
    });
    t.diagnostic(`palette: last chip bottom ${pal.lastBottom.toFixed(0)} px, panel bottom ${pal.panelBottom.toFixed(0)} px`);
    assert.ok(pal.lastBottom <= pal.panelBottom && pal.lastRight <= pal.panelRight, `a palette chip is clipped: ${JSON.stringify(pal)}`);

    // a share-link message does not move the view
    const before = await page.locator('canvas.viewer-canvas').boundingBox();
    await page.locator('.tb-share').click();
    await page.waitForFunction(() => /Share link/.test(window.__multiact.genStatus().text), null, { timeout: 10_000 });
    const afterShare = await page.locator('canvas.viewer-canvas').boundingBox();
    t.diagnostic(`view ${before.height} px high before the share link, ${afterShare.height} px after`);
    assert.ok(Math.abs(afterShare.y - before.y) <= 1 && Math.abs(afterShare.height - before.height) <= 1, `the share-link message moved the view: ${JSON.stringify({ before, afterShare })}`);
    assert.doesNotMatch(await page.evaluate(() => window.__multiact.shareUrl()), /demo=/);

    // Clear, reload: the cleared timeline is kept (not a first visit any more)
    await page.locator('.tb-clear').click();
    await page.waitForTimeout(600); // (the autosave's 250 ms debounce)
    await page.reload({ waitUntil: 'load' });
    await hookReady(page);
    await appReady(page, 120_000);
    assert.deepEqual(await labelsOf(page), [], 'a cleared timeline came back as the demo');
    assert.deepEqual(errors, []);
  });

  it('?demo=0 opens a first visit empty', async () => {
    const { page } = await openFresh(app);
    assert.deepEqual(await labelsOf(page), []);
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), 0);
  });
});
