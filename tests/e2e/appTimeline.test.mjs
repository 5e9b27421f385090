/**
 * A long timeline (20 chips, over 60 s) at 1280 x 800: the strip follows the playhead while the
 * motion plays, a scroll of the user's own pauses that, Ctrl+wheel and a two-finger pinch zoom it
 * around the pointer, and no chip label is cut.
 * Run: node --test tests/e2e/appTimeline.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

const LABELS = ['walk', 'wave-right-hand', 'bow', 'kick', 'raise-up-both-hands', 'call', 'guide', 'dance-short', 'punch', 'stand'];

/** The strip's scroll, the scale (from the first chip: its left / its start frame) and the head. */
function strip(page) {
  return page.evaluate(() => {
    const s = document.querySelector('#timeline');
    const m = window.__multiact;
    const chips = [...document.querySelectorAll('.seg-chip')];
    const w = chips[1].getBoundingClientRect();
    const w0 = chips[0].getBoundingClientRect();
    const spans = m.timeline().segments;
    const head = document.querySelector('.scrub-head').getBoundingClientRect();
    const box = s.getBoundingClientRect();
    return {
      left: s.scrollLeft, width: s.clientWidth, scrollWidth: s.scrollWidth, boxLeft: box.left,
      px: w.width / spans[1].duration, chip0: w0.left, frame: m.frame(), headX: head.left,
      headVisible: head.left >= box.left && head.left <= box.right,
      cut: chips.filter((c) => [...c.querySelectorAll('.seg-name, .seg-info')].some((e) => e.scrollWidth > e.clientWidth + 1)).map((c) => c.textContent),
    };
  });
}

describe('long timeline', { timeout: 900_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('follows the playhead, zooms with Ctrl+wheel and pinch, keeps labels whole', async (t) => {
    const { page, errors } = await openFresh(app);
    for (let k = 0; k < 20; k++) {
      await page.locator(`.palette-chip[data-label="${LABELS[k % LABELS.length]}"]`).focus();
      await page.keyboard.press('Enter');
    }
    const wait = await waitGenerated(page, 20, 600_000);
    const total = await page.evaluate(() => window.__multiact.numFrames());
    t.diagnostic(`20 chips generated in ${wait} ms; ${total} frames (${total / 20} s)`);
    assert.ok(total > 1300, `the timeline is ${total / 20} s long, not over 65 s`);

    let s = await strip(page);
    t.diagnostic(`scale ${s.px.toFixed(2)} px/frame, strip ${s.scrollWidth} px in ${s.width} px`);
    assert.deepEqual(s.cut, [], 'chip labels cut');
    assert.ok(s.scrollWidth > s.width * 2, 'the strip is longer than its view');

    // follow: a seek to 60 s while playing brings the playhead into view; so does playing on past the edge
    await page.evaluate(() => { window.__multiact.viewer.play(); window.__multiact.viewer.seek(1200); });
    await page.waitForTimeout(400);
    s = await strip(page);
    t.diagnostic(`at frame ${s.frame}: scrollLeft ${s.left}, head at ${s.headX.toFixed(0)} px`);
    assert.ok(s.frame >= 1200 && s.headVisible && s.left > 0, `the strip does not show the playhead at 60 s: ${JSON.stringify(s)}`);
    await app.screenshot(page, 'timeline-60s');
    // playing on: a frame past the view's right edge brings the strip along
    const past = Math.min(total - 30, Math.floor((s.left + s.width + 40) / s.px));
    await page.evaluate((f) => window.__multiact.viewer.seek(f), past);
    await page.waitForFunction(() => {
      const h = document.querySelector('.scrub-head').getBoundingClientRect();
      const b = document.querySelector('#timeline').getBoundingClientRect();
      return h.left >= b.left && h.left <= b.right;
    }, null, { timeout: 5_000 });
    s = await strip(page);
    t.diagnostic(`played on to frame ${s.frame} (past the right edge): scrollLeft ${s.left}`);

    // the user's own scroll is not undone while it lasts (the playhead back at 60 s, well off the start)
    await page.evaluate(() => window.__multiact.viewer.seek(1200));
    await page.waitForTimeout(300);
    await page.mouse.move(640, (await page.locator('#timeline').boundingBox()).y + 40);
    await page.mouse.wheel(-100000, 0); // (sideways: the strip scrolls back to its start)
    await page.waitForTimeout(800);
    s = await strip(page);
    assert.ok(s.left < 50 && s.frame > 1200 && !s.headVisible, `the strip jumped back to the playhead after the user scrolled it away: ${JSON.stringify(s)}`);

    // Ctrl+wheel zooms around the pointer (paused, so that nothing else scrolls)
    await page.evaluate(() => window.__multiact.viewer.pause());
    const tl = await page.locator('#timeline').boundingBox();
    const x = tl.x + 500;
    const before = await strip(page);
    const frameAt = (st) => (st.left + x - st.boxLeft - 16) / st.px;
    await page.keyboard.down('Control');
    await page.mouse.move(x, tl.y + 40);
    await page.mouse.wheel(0, -300);
    await page.keyboard.up('Control');
    await page.waitForTimeout(300);
    const zoomed = await strip(page);
    t.diagnostic(`Ctrl+wheel: ${before.px.toFixed(2)} -> ${zoomed.px.toFixed(2)} px/frame; frame under the pointer ${frameAt(before).toFixed(1)} -> ${frameAt(zoomed).toFixed(1)}`);
    assert.ok(zoomed.px > before.px * 1.5, 'Ctrl+wheel up zooms in');
    assert.ok(Math.abs(frameAt(zoomed) - frameAt(before)) < 3, 'the frame under the pointer stays there');
    assert.equal(await page.evaluate(() => window.visualViewport.scale), 1, 'the page itself zoomed');

    // a two-finger pinch (touch events on the strip) zooms out
    await page.evaluate(({ x, y }) => {
      const el = document.querySelector('#timeline');
      const touches = (d) => [new Touch({ identifier: 1, target: el, clientX: x - d, clientY: y }), new Touch({ identifier: 2, target: el, clientX: x + d, clientY: y })];
      const fire = (type, d) => { const ts = touches(d); el.dispatchEvent(new TouchEvent(type, { touches: ts, targetTouches: ts, changedTouches: ts, bubbles: true, cancelable: true })); };
      fire('touchstart', 200);
      for (const d of [170, 140, 110, 80, 50]) fire('touchmove', d);
      el.dispatchEvent(new TouchEvent('touchend', { touches: [], bubbles: true }));
    }, { x, y: tl.y + 40 });
    await page.waitForTimeout(300);
    const pinched = await strip(page);
    t.diagnostic(`pinch in (400 -> 100 px apart): ${zoomed.px.toFixed(2)} -> ${pinched.px.toFixed(2)} px/frame`);
    assert.ok(Math.abs(pinched.px - zoomed.px / 4) < 0.3 || pinched.px < zoomed.px / 2, 'a pinch zooms out');
    assert.deepEqual(errors, []);
  });
});
