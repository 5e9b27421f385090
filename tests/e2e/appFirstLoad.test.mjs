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
    // (60 s: a loaded machine)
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

  it('loop the selected chip: the playhead stays in its frames over wraps; the notes stay in view', async (t) => {
    const { page, errors } = await app.open(); // the demo (a first visit of this test's profile was cleared above)
    await appReady(page, 120_000);
    if ((await labelsOf(page)).length === 0) { // (the first test's Clear is autosaved: add three chips)
      for (const k of [0, 1, 2]) await page.locator('.palette-chip').nth(k).click();
    }
    await waitGenerated(page, 3, 300_000);
    // The "?" legend and the model note sit outside the strip's scroller (they stay in view when it scrolls).
    const notes = await page.evaluate(() => ({
      legendInScroller: !!document.querySelector('#timeline .timeline-legend'),
      noteInScroller: !!document.querySelector('#timeline .model-note'),
      legendUnder: !!document.querySelector('#timeline-notes .timeline-legend'),
    }));
    assert.deepEqual(notes, { legendInScroller: false, noteInScroller: false, legendUnder: true });
    await page.evaluate(() => { const s = document.getElementById('timeline'); s.scrollLeft = s.scrollWidth; });
    for (const sel of ['.model-note']) {
      if (!(await page.locator(sel).count())) continue;
      const b = await page.locator(sel).boundingBox();
      assert.ok(b && b.x >= 0 && b.x < 1280 && b.width > 0, `${sel} is off screen after scrolling the strip: ${JSON.stringify(b)}`);
    }

    const url0 = await page.evaluate(() => window.__multiact.shareUrl());
    await page.locator('.seg-chip').nth(1).click();
    await page.locator('.insp-loop').check();
    const span = await page.evaluate(() => { const s = window.__multiact.app.spans[1]; return [s.start, s.end]; });
    assert.deepEqual(await page.evaluate(() => window.__multiact.viewer.player.range), span, 'the loop range is the chip\'s frames');
    assert.equal(await page.evaluate(() => window.__multiact.playing()), true, 'looping a chip plays it');
    // sample the frame for one pass and a half of the chip: it wraps, and never leaves the chip
    const ms = ((span[1] - span[0]) / 20) * 1500 + 1000;
    const seen = await page.evaluate(async (d) => {
      const out = [];
      const t0 = performance.now();
      while (performance.now() - t0 < d) { out.push(window.__multiact.frame()); await new Promise((r) => setTimeout(r, 40)); }
      return out;
    }, ms);
    const wraps = seen.filter((f, k) => k > 0 && f < seen[k - 1]).length;
    t.diagnostic(`chip 2 frames [${span[0]}, ${span[1]}): ${seen.length} samples from ${Math.min(...seen)} to ${Math.max(...seen)}, ${wraps} wrap(s)`);
    assert.ok(seen.every((f) => f >= span[0] && f < span[1]), `the playhead left the chip: ${seen.filter((f) => f < span[0] || f >= span[1])}`);
    assert.ok(wraps >= 1, 'the playhead did not wrap within the chip');
    assert.equal(await page.evaluate(() => window.__multiact.shareUrl()), url0, 'the loop is view state: the share link does not change');
    // L toggles it (focus on the view); no selection ends it
    await page.locator('canvas.viewer-canvas').focus();
    await page.keyboard.press('l');
    assert.equal(await page.evaluate(() => window.__multiact.viewer.player.range), null, 'L did not end the loop');
    assert.equal(await page.locator('.insp-loop').isChecked(), false);
    await page.keyboard.press('l');
    assert.deepEqual(await page.evaluate(() => window.__multiact.viewer.player.range), span, 'L did not loop the chip again');
    await page.locator('.insp-close').click();
    assert.equal(await page.evaluate(() => window.__multiact.viewer.player.range), null, 'deselecting the chip did not end its loop');
    assert.deepEqual(errors, []);
  });

  it('?demo=0 opens a first visit empty', async () => {
    const { page } = await openFresh(app);
    assert.deepEqual(await labelsOf(page), []);
    assert.equal(await page.evaluate(() => window.__multiact.numFrames()), 0);
  });
});
