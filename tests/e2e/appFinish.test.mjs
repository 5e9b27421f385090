/**
 * Clean-up (motion finishing, src/core/finish) in the page: on by default, the three boxes and the
 * "as generated" switch re-finish without regenerating, the share link carries them and replays
 * bit-identical frames, old links read as all on, the inspector and status say what changed.
 * Run: node --test tests/e2e/appFinish.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { appReady, openFresh, waitGenerated } from './appHelpers.mjs';

const boxes = (page) => page.$$eval('.cleanup input', (els) => Object.fromEntries(els.map((e) => [e.name, e.checked])));

// 900 s: the build (about 2 min), a fresh browser's first page (1 min) and two 3-chip generations on a loaded machine
describe('clean-up controls', { timeout: 900_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('finishing is on by default, toggles without regenerating, and the link replays it', async (t) => {
    const { page, errors } = await openFresh(app);
    page.setDefaultTimeout(120_000); // actions wait for the page's main thread: 30 s ran out at load 27
    assert.deepEqual(await boxes(page), { seams: true, ground: true, feet: true, asGenerated: false });
    for (const k of [0, 3, 1]) {
      await page.locator('.palette-chip').nth(k).focus();
      await page.keyboard.press('Enter');
    }
    await waitGenerated(page, 3, 300_000);
    const shown = await page.evaluate(() => window.__multiact.frames());
    const raw = await page.evaluate(() => window.__multiact.rawFrames());
    assert.equal(shown.length, raw.length);
    assert.notDeepEqual(shown, raw, 'finishing changed the shown motion');
    const fin = await page.evaluate(() => window.__multiact.finish());
    assert.equal(fin.reports.length, 3);
    t.diagnostic(`reports: ${fin.reports.map((r) => `seam ${r.seamCm.toFixed(1)} cm, lift ${r.groundLiftCm.toFixed(1)} cm, feet ${r.footLockCm.toFixed(1)} cm`).join(' | ')}`);
    assert.equal(fin.reports[0].seamCm, 0);
    // a seam that is already as continuous as the motion before it is left alone (seam 0); the others are smoothed
    assert.ok(fin.reports.slice(1).some((r) => r.seamCm > 0), 'a later step has a smoothed seam');
    // the inspector says what clean-up did to the selected chip
    await page.locator('.seg-chip').nth(1).click();
    assert.match(await page.locator('.insp-finish').textContent(), /^Clean-up: seam smoothed: \d+\.\d cm · .* · feet held: up to \d+\.\d cm\.$/);
    const steps = await page.evaluate(() => window.__multiact.app.stepTimes.length);

    // "as generated": the raw output, bit for bit, and nothing regenerated
    await page.locator('.cleanup-asGenerated input').check();
    assert.deepEqual(await page.evaluate(() => window.__multiact.frames()), raw);
    assert.equal(await page.evaluate(() => window.__multiact.app.stepTimes.length), steps);
    assert.ok(await page.locator('.cleanup-feet input').isDisabled());
    assert.match(await page.locator('.insp-finish').textContent(), /shown as generated/);
    await app.screenshot(page, 'app-cleanup-raw');
    await page.locator('.cleanup-asGenerated input').uncheck();
    assert.deepEqual(await page.evaluate(() => window.__multiact.frames()), shown, 'back on: the same finished frames');

    // feet off: a different motion, recorded in the link; the link replays it exactly
    await page.locator('.cleanup-feet input').uncheck();
    const noFeet = await page.evaluate(() => window.__multiact.frames());
    assert.notDeepEqual(noFeet, shown);
    assert.notDeepEqual(noFeet, raw);
    assert.equal(await page.evaluate(() => window.__multiact.app.stepTimes.length), steps, 'toggling never regenerates');
    const url = await page.evaluate(() => window.__multiact.shareUrl());
    await app.screenshot(page, 'app-cleanup-controls');
    assert.deepEqual(errors, []);
    await page.close();

    const p2 = await app.open(new URL(url).hash);
    p2.page.setDefaultTimeout(120_000);
    await appReady(p2.page, 120_000);
    assert.deepEqual(await boxes(p2.page), { seams: true, ground: true, feet: false, asGenerated: false });
    await waitGenerated(p2.page, 3, 300_000);
    assert.deepEqual(await p2.page.evaluate(() => window.__multiact.frames()), noFeet, 'the link replays bit-identical frames');
    assert.deepEqual(p2.errors, []);
    await p2.page.close();
  });

  it('an old link (no clean-up field) reads as all on; a malformed one says so and keeps the chips', async () => {
    const { page, errors } = await openFresh(app);
    page.setDefaultTimeout(120_000);
    await page.locator('.palette-chip').nth(0).focus();
    await page.keyboard.press('Enter');
    await waitGenerated(page, 1);
    const hash = new URL(await page.evaluate(() => window.__multiact.shareUrl())).hash;
    await page.close();
    // the link's payload without its last field: the chips, then the check
    const b64 = hash.slice(4).replace(/-/g, '+').replace(/_/g, '/');
    const bytes = [...Buffer.from(b64, 'base64')];
    const check = (payload) => {
      let h = 0x811c9dc5;
      for (const x of payload) h = Math.imul(h ^ x, 0x01000193) >>> 0;
      const c = ((h >>> 16) ^ h) & 0xffff;
      return `#v1.${Buffer.from([...payload, c & 0xff, c >> 8]).toString('base64url')}`;
    };
    const chips = bytes.slice(0, -5); // tag, version, bits, check (2)
    assert.deepEqual(bytes.slice(-5, -2), [1, 1, 7], 'the link ends with the clean-up field (version 1, all on)');
    const oldLink = await app.open(check(chips));
    await appReady(oldLink.page, 120_000);
    assert.deepEqual(await boxes(oldLink.page), { seams: true, ground: true, feet: true, asGenerated: false });
    assert.equal(await oldLink.page.evaluate(() => window.__multiact.genStatus().notice), '');
    await oldLink.page.close();
    const bad = await app.open(check([...chips, 1, 1, 99]));
    await appReady(bad.page, 120_000);
    assert.match(await bad.page.evaluate(() => window.__multiact.genStatus().notice), /clean-up value 99 is not a combination/);
    assert.equal(await bad.page.evaluate(() => window.__multiact.timeline().segments.length), 1, 'the timeline survives');
    assert.deepEqual(await boxes(bad.page), { seams: true, ground: true, feet: true, asGenerated: false });
    assert.deepEqual([...errors, ...bad.errors], []);
    await bad.page.close();
  });
});
