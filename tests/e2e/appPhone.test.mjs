/**
 * The phone layout (390 x 844, touch emulation: touch events, `pointer: coarse`, no mouse): every
 * desktop action done by touch. The 3D view takes at least half the screen, every tap target is
 * at least 44 x 44 px, the toolbar sits in a menu and the inspector is a bottom sheet.
 * Run: node --test tests/e2e/appPhone.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

const W = 390, H = 844;

/** Visible interactive elements smaller than 44 x 44 px (inline links in running text excepted). */
function smallTargets(page) {
  return page.evaluate(() => {
    const out = [];
    const sel = 'button, select, input:not([type=checkbox]):not([type=file]):not(.visually-hidden), [role=option], [role=slider], [tabindex="0"], label:has(> input[type=checkbox]), label.button';
    for (const e of document.querySelectorAll(sel)) {
      if (e.closest('.credits')) continue;
      const r = e.getBoundingClientRect();
      const st = getComputedStyle(e);
      if (r.width === 0 || r.height === 0 || st.visibility === 'hidden') continue;
      // only what is on screen (the palette and timeline rows scroll sideways)
      if (r.right <= 0 || r.left >= innerWidth || r.bottom <= 0 || r.top >= innerHeight) continue;
      if (r.width < 44 || r.height < 44) out.push(`${e.tagName.toLowerCase()}.${[...e.classList].join('.')} "${(e.textContent ?? '').trim().slice(0, 20)}" ${Math.round(r.width)}x${Math.round(r.height)}`);
    }
    return out;
  });
}

const seg = (page) => page.evaluate(() => window.__multiact.timeline().segments);

describe('phone layout (touch)', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: W, height: H }, touch: true }); });
  after(async () => { await app?.close(); });

  it('every desktop action by touch; the view is half the screen; 44 px targets', async (t) => {
    const { page, errors } = await openFresh(app);
    assert.equal(await page.evaluate(() => matchMedia('(pointer: coarse)').matches), true, 'touch emulation is on');

    // Layout: the 3D view at least half the screen; the toolbar folded away; nothing past the right edge.
    const canvas = await page.locator('canvas.viewer-canvas').boundingBox();
    t.diagnostic(`3D view ${canvas.width}x${canvas.height} of ${W}x${H}`);
    assert.ok(canvas.height >= H / 2, `the 3D view is ${canvas.height} px high, under half of ${H}`);
    assert.equal(await page.locator('.tb-share').isVisible(), false, 'the toolbar is in the menu');
    assert.ok(await page.evaluate(() => document.documentElement.scrollWidth) <= W, 'the page scrolls sideways');
    assert.match(await page.locator('.timeline-empty').innerText(), /Tap an action/);
    assert.deepEqual(await smallTargets(page), [], 'tap targets under 44 px');

    // Add: tap two palette chips; drag a third onto the timeline with a finger.
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await page.locator('.palette-chip').nth(0).tap();
    await page.locator('.palette-chip').nth(3).tap();
    const cdp = await page.context().newCDPSession(page);
    const touch = (type, x, y) => cdp.send('Input.dispatchTouchEvent', { type, touchPoints: type === 'touchEnd' ? [] : [{ x, y }] });
    const a = await page.locator('.palette-chip').nth(1).boundingBox();
    const tr = await page.locator('.timeline').boundingBox();
    const p0 = [a.x + a.width / 2, a.y + a.height / 2];
    const p1 = [tr.x + tr.width - 20, tr.y + tr.height - 20]; // past the two chips (they fit the width)
    // Down first (a sideways start is a swipe that scrolls the palette row), then across.
    // At a finger's pace (20 ms a step), and across only once the page has taken the drag (its
    // ghost chip shows): under load the browser coalesced the moves into one diagonal scroll start,
    // which touch-action pan-x lets scroll the palette row, cancelling the drag (3 runs of 4 at load 25).
    const step = () => page.waitForTimeout(20);
    await touch('touchStart', ...p0);
    for (let k = 1; k <= 5; k++) { await step(); await touch('touchMove', p0[0], p0[1] + (p1[1] - p0[1]) * k / 5); }
    await page.locator('.drag-ghost').waitFor({ timeout: 15_000 });
    for (let k = 1; k <= 5; k++) { await step(); await touch('touchMove', p0[0] + (p1[0] - p0[0]) * k / 5, p1[1]); }
    await step();
    await touch('touchEnd', 0, 0);
    await page.waitForFunction(() => window.__multiact.timeline().segments.length === 3, null, { timeout: 15_000 });
    assert.deepEqual((await seg(page)).map((s) => s.label), [labels[0], labels[3], labels[1]]);
    await waitGenerated(page, 3);
    assert.equal(await page.locator('#inspector').isVisible(), false, 'adding a chip does not open the sheet');

    // Select: a tap on a timeline chip opens the bottom sheet over the lower half, the view stays.
    await page.locator('.seg-chip').nth(1).tap();
    // the tap's click must not land on the sheet that it opens (it hit "Later" and moved the chip)
    assert.deepEqual((await seg(page)).map((s) => s.label), [labels[0], labels[3], labels[1]], 'the tap that opens the sheet edits nothing');
    assert.equal(await page.locator('.insp-title').innerText(), `2. ${labels[3]}`, 'the sheet shows the tapped chip');
    const sheet = await page.locator('#inspector').boundingBox();
    t.diagnostic(`sheet ${sheet.width}x${sheet.height} at y ${sheet.y}`);
    assert.ok(sheet.width >= W - 1 && sheet.y + sheet.height >= H - 1, 'the inspector is a bottom sheet');
    assert.ok(sheet.y > H * 0.4, `the sheet covers the view (top at ${sheet.y})`);
    assert.deepEqual(await smallTargets(page), [], 'tap targets under 44 px (sheet open)');
    await app.screenshot(page, 'phone-sheet');

    // Length: + and - (0.5 s), typed; style; transition typed, then back to the default.
    const d0 = (await seg(page))[1].duration;
    await page.locator('.insp-longer').tap();
    assert.equal((await seg(page))[1].duration, d0 + 10);
    await page.locator('.insp-shorter').tap();
    await page.locator('.insp-shorter').tap();
    assert.equal((await seg(page))[1].duration, d0 - 10);
    await page.locator('.insp-duration').tap();
    await page.locator('.insp-duration').fill('2');
    await page.locator('.insp-duration').press('Enter');
    await page.waitForFunction(() => window.__multiact.timeline().segments[1].duration === 40, null, { timeout: 5_000 });
    const styles = await page.$$eval('.insp-style option', (os) => os.map((o) => o.value));
    if (styles.length > 1) {
      await page.locator('.insp-style').selectOption(styles[1]);
      assert.equal((await seg(page))[1].style, styles[1]);
    }
    await page.locator('.insp-transition').fill('0.5');
    await page.locator('.insp-transition').press('Enter');
    await page.waitForFunction(() => window.__multiact.timeline().segments[1].transition === 10, null, { timeout: 5_000 });
    await page.locator('.insp-check').tap();
    await page.waitForFunction(() => window.__multiact.timeline().segments[1].transition === undefined, null, { timeout: 5_000 });

    // Move: later, then earlier (the sheet follows the chip).
    await page.locator('.insp-later').tap();
    assert.deepEqual((await seg(page)).map((s) => s.label), [labels[0], labels[1], labels[3]]);
    await page.locator('.insp-earlier').tap();
    assert.deepEqual((await seg(page)).map((s) => s.label), [labels[0], labels[3], labels[1]]);
    await waitGenerated(page, 3);

    // Resample; Alternatives: preview take 2, keep it.
    const s0 = (await seg(page))[1].seed;
    await page.locator('.insp-resample').tap();
    const s1 = (await seg(page))[1].seed;
    assert.notEqual(s1, s0);
    await waitGenerated(page, 3);
    await page.locator('.insp-alts').tap();
    await page.locator('.alt-preview').nth(3).waitFor({ timeout: 60_000 });
    await page.locator('.alt-preview').nth(1).tap();
    await page.locator('.alt-keep').tap();
    assert.notEqual((await seg(page))[1].seed, s1);
    await waitGenerated(page, 3);

    // Remove (sheet), then Done closes the sheet of another chip.
    await page.locator('.insp-remove').tap();
    assert.equal((await seg(page)).length, 2);
    await page.locator('.seg-chip').nth(0).tap();
    await page.locator('.insp-close').tap();
    assert.equal(await page.locator('#inspector').isVisible(), false, 'Done closes the sheet');

    // Playback: pause/play; seek by tapping the scrub bar; loop, follow, speed.
    await waitGenerated(page, 2);
    await page.locator('.pc-play').tap();
    assert.equal(await page.evaluate(() => window.__multiact.playing()), false);
    const sb = await page.locator('.scrub').boundingBox();
    await page.touchscreen.tap(sb.x + 60, sb.y + sb.height / 2);
    const f = await page.evaluate(() => window.__multiact.frame());
    assert.ok(f > 10 && f < 60, `a tap on the scrub bar at 60 px seeks to frame ${f}`);
    await page.locator('.pc-play').tap();
    assert.equal(await page.evaluate(() => window.__multiact.playing()), true);
    const loop0 = await page.evaluate(() => window.__multiact.viewer.loop);
    await page.locator('.pc-toggle', { hasText: 'Loop' }).tap();
    assert.equal(await page.evaluate(() => window.__multiact.viewer.loop), !loop0);
    await page.locator('.pc-toggle', { hasText: 'Follow' }).tap();
    assert.equal(await page.evaluate(() => window.__multiact.viewer.follow), false);
    await page.locator('.pc-speed').selectOption('0.5');
    assert.equal(await page.evaluate(() => window.__multiact.viewer.speed), 0.5);

    // Camera: a one-finger drag on the view orbits it.
    const cam0 = await page.evaluate(() => window.__multiact.viewer.rig.camera.position.toArray());
    const c = [canvas.x + canvas.width / 2, canvas.y + canvas.height / 2];
    await touch('touchStart', ...c);
    for (let k = 1; k <= 6; k++) await touch('touchMove', c[0] + 15 * k, c[1]);
    await touch('touchEnd', 0, 0);
    const cam1 = await page.evaluate(() => window.__multiact.viewer.rig.camera.position.toArray());
    assert.notDeepEqual(cam1, cam0, 'the camera did not orbit');

    // Clean-up: "as generated" and back.
    await page.locator('.cleanup-asGenerated').tap();
    assert.equal(await page.evaluate(() => window.__multiact.finish().settings.asGenerated), true);
    await page.locator('.cleanup-asGenerated').tap();
    assert.equal(await page.evaluate(() => window.__multiact.finish().settings.asGenerated), false);

    // The menu: its targets, share link, embed code, a download, undo/redo, clear, the file pickers.
    await page.locator('#menu-toggle').tap();
    assert.equal(await page.locator('#menu-toggle').getAttribute('aria-expanded'), 'true');
    assert.deepEqual(await smallTargets(page), [], 'tap targets under 44 px (menu open)');
    await page.locator('.tb-share').tap();
    await page.waitForFunction(() => /Share link/.test(window.__multiact.genStatus().text), null, { timeout: 5_000 });
    assert.equal(await page.locator('.tb-share').isVisible(), false, 'an action closes the menu');
    await page.locator('#menu-toggle').tap();
    await page.locator('.tb-embed').tap();
    await page.waitForFunction(() => /Embed code/.test(window.__multiact.genStatus().text), null, { timeout: 5_000 });
    await page.locator('#menu-toggle').tap();
    await page.locator('.tb-export').tap(); // the export dialog: NPZ, then Download
    await page.locator('.export-dialog[open]').waitFor({ timeout: 10_000 });
    await page.locator('.export-dialog input[name="format"][value="npz"]').tap();
    const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60_000 }), page.locator('.export-go').tap()]);
    assert.match(dl.suggestedFilename(), /\.npz$/);
    await page.locator('.export-dialog[open]').waitFor({ state: 'detached', timeout: 10_000 }).catch(() => {});
    for (const [sel, what] of [['.file-picker .button', 'motion'], ['.smplh-load', 'SMPL-H'], ['.model-local', 'model']]) {
      await page.locator('#menu-toggle').tap();
      const [chooser] = await Promise.all([page.waitForEvent('filechooser', { timeout: 5_000 }), page.locator(sel).tap()]);
      assert.ok(chooser, `a tap opens the ${what} file chooser`);
      await page.keyboard.press('Escape'); // (closes the menu, the chooser was never shown)
      if (await page.locator('#menu-toggle').getAttribute('aria-expanded') === 'true') await page.locator('#menu-toggle').tap();
    }
    const before = (await seg(page)).map((s) => s.label);
    await page.locator('#menu-toggle').tap();
    await page.locator('.tb-clear').tap();
    assert.equal((await seg(page)).length, 0);
    await page.locator('#menu-toggle').tap();
    await page.locator('.tb-undo').tap();
    assert.deepEqual((await seg(page)).map((s) => s.label), before);
    await page.locator('#menu-toggle').tap();
    await page.locator('.tb-redo').tap();
    assert.equal((await seg(page)).length, 0);
    assert.deepEqual(errors, []);
  });

  it('the view controls by touch: camera views and reset, frame steps, loop the chip, the software hint', async (t) => {
    const { page, errors } = await openFresh(app);
    await page.locator('.palette-chip').nth(0).tap();
    await page.locator('.palette-chip').nth(1).tap();
    await waitGenerated(page, 2);
    assert.deepEqual(await smallTargets(page), [], 'tap targets under 44 px (with the view controls)');
    await page.evaluate(() => { window.__multiact.viewer.pause(); window.__multiact.viewer.follow = false; });
    const cam = () => page.evaluate(() => window.__multiact.camera().position);
    let prev = await cam();
    for (const view of ['front', 'side', 'top', 'reset']) {
      await page.locator(`.cam-${view}`).tap();
      const now = await cam();
      t.diagnostic(`${view}: camera at ${now.map((x) => x.toFixed(2)).join(', ')}`);
      assert.ok(Math.hypot(now[0] - prev[0], now[1] - prev[1], now[2] - prev[2]) > 0.3, `the ${view} tap did not move the camera`);
      prev = now;
    }
    // frame steps: exactly one frame each
    await page.evaluate(() => window.__multiact.viewer.seek(30));
    await page.locator('.pc-next').tap();
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 31);
    await page.locator('.pc-prev').tap();
    assert.equal(await page.evaluate(() => window.__multiact.frame()), 30);
    // loop the second chip from its sheet
    await page.locator('.seg-chip').nth(1).tap();
    await page.locator('.insp-loop-label').tap();
    const span = await page.evaluate(() => { const s = window.__multiact.app.spans[1]; return [s.start, s.end]; });
    assert.deepEqual(await page.evaluate(() => window.__multiact.viewer.player.range), span);
    assert.deepEqual(await smallTargets(page), [], 'tap targets under 44 px (sheet open)');
    const seen = await page.evaluate(async () => {
      const out = [];
      for (let k = 0; k < 40; k++) { out.push(window.__multiact.frame()); await new Promise((r) => setTimeout(r, 50)); }
      return out;
    });
    assert.ok(seen.every((f) => f >= span[0] && f < span[1]), `the playhead left the looped chip: ${seen}`);
    await page.locator('.insp-close').tap();
    assert.equal(await page.evaluate(() => window.__multiact.viewer.player.range), null, 'Done did not end the loop');
    // the software-rendering hint is shown, and its button is in reach of a finger
    assert.equal(await page.evaluate(() => window.__multiact.rendering().software), true);
    assert.ok(await page.locator('.view-stats').isVisible(), 'the software-rendering hint is not shown');
    const full = await page.locator('.view-full').boundingBox();
    assert.ok(full.width >= 44 && full.height >= 44, `Full quality is ${full.width}x${full.height}`);
    assert.deepEqual(errors, []);
  });
});
