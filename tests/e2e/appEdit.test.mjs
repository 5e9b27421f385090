/**
 * Editing chips: drag the right edge to change the duration, type it in the inspector, remove a
 * chip with Delete, Alternatives (a batch of takes; preview one, keep it), and autosave surviving
 * a reload.
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { appReady, dragChip, openFresh, waitGenerated } from './appHelpers.mjs';

describe('chip editing', { timeout: 400_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('resize, type, alternatives, delete, autosave', async (t) => {
    const { page, errors } = await openFresh(app);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await dragChip(page, labels[0]);
    await dragChip(page, labels[1]);
    await dragChip(page, labels[2]);
    await waitGenerated(page, 3);
    const seg = () => page.evaluate(() => window.__multiact.timeline().segments);
    const d0 = (await seg())[1].duration;

    // Drag the right edge of chip 2 by +60 px.
    const h = await page.locator('.seg-handle').nth(1).boundingBox();
    await page.mouse.move(h.x + h.width / 2, h.y + h.height / 2);
    await page.mouse.down();
    await page.mouse.move(h.x + 30, h.y + h.height / 2, { steps: 4 });
    await page.mouse.move(h.x + 60, h.y + h.height / 2, { steps: 4 });
    await page.mouse.up();
    const d1 = (await seg())[1].duration;
    t.diagnostic(`edge drag: ${d0} -> ${d1} frames`);
    assert.ok(d1 > d0, `duration did not grow: ${d0} -> ${d1}`);
    await waitGenerated(page, 3);

    // Type a duration in the inspector (chip 2 is selected by the edge drag's chip).
    await page.locator('.seg-chip').nth(1).click();
    await page.locator('.insp-duration').fill('1.65'); // seconds: 33 frames
    await page.locator('.insp-duration').press('Enter');
    await page.waitForFunction(() => window.__multiact.timeline().segments[1].duration === 33, null, { timeout: 5_000 });
    await page.locator('.insp-duration').fill('0.1');
    await page.locator('.insp-duration').press('Enter');
    assert.match(await page.locator('.insp-note').textContent(), /The action must last 0\.4 to [\d.]+ s \(got 0\.1\); kept 1\.65 s/);
    assert.equal((await seg())[1].duration, 33);
    await waitGenerated(page, 3);

    // Alternatives for chip 2: four takes in one batch, preview take 3, keep it.
    const seedBefore = (await seg())[1].seed;
    await page.locator('.insp-alts').click();
    await page.locator('.alt-preview').nth(3).waitFor({ timeout: 60_000 });
    await page.locator('.alt-preview').nth(2).click();
    await app.screenshot(page, 'app-alternatives');
    await page.locator('.alt-keep').click();
    const seedAfter = (await seg())[1].seed;
    assert.notEqual(seedAfter, seedBefore);
    await waitGenerated(page, 3);
    t.diagnostic(`kept take 3: seed ${seedBefore} -> ${seedAfter}`);

    // Delete chip 3 from the keyboard.
    await page.locator('.seg-chip').nth(2).focus();
    await page.keyboard.press('Delete');
    assert.deepEqual((await seg()).map((s) => s.label), labels.slice(0, 2));
    await waitGenerated(page, 2);

    // Autosave: a reload brings the same timeline back and regenerates the same frames.
    const before = { tl: await seg(), frames: await page.evaluate(() => window.__multiact.frames()) };
    await page.waitForTimeout(400); // the autosave is debounced
    await page.reload({ waitUntil: 'domcontentloaded' });
    await page.waitForFunction(() => window.__multiact?.appReady, null, { timeout: 60_000 });
    await appReady(page);
    await waitGenerated(page, 2);
    assert.deepEqual(await seg(), before.tl);
    assert.deepEqual(await page.evaluate(() => window.__multiact.frames()), before.frames);
    await app.screenshot(page, 'app-after-reload');
    assert.deepEqual(errors.filter((e) => !/ERR_ABORTED/.test(e)), []);
  });

  it('touch: a finger drags a palette chip onto the timeline', async () => {
    const { page, errors } = await openFresh(app);
    const cdp = await page.context().newCDPSession(page);
    await cdp.send('Emulation.setTouchEmulationEnabled', { enabled: true, maxTouchPoints: 1 });
    const label = await page.locator('.palette-chip').nth(2).getAttribute('data-label');
    const a = await page.locator('.palette-chip').nth(2).boundingBox();
    const b = await page.locator('.timeline-track').boundingBox();
    const touch = (type, x, y) => cdp.send('Input.dispatchTouchEvent', { type, touchPoints: type === 'touchEnd' ? [] : [{ x, y }] });
    await touch('touchStart', a.x + a.width / 2, a.y + a.height / 2);
    for (let k = 1; k <= 8; k++) {
      await touch('touchMove', a.x + a.width / 2 + (b.x + b.width / 2 - a.x - a.width / 2) * k / 8, a.y + a.height / 2 + (b.y + b.height / 2 - a.y - a.height / 2) * k / 8);
    }
    await touch('touchEnd', 0, 0);
    await page.waitForFunction(() => window.__multiact.timeline().segments.length === 1, null, { timeout: 5_000 });
    assert.equal(await page.evaluate(() => window.__multiact.timeline().segments[0].label), label);
    await waitGenerated(page, 1);
    assert.deepEqual(errors, []);
  });
});
