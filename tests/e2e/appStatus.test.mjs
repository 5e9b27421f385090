/**
 * One status area whose messages end with the state they describe; seconds on screen; the "?"
 * legend; the messages that were wrong (a broken v1 link, an unknown ?backend=).
 * Run: node --test tests/e2e/appStatus.test.mjs
 */
import assert from 'node:assert/strict';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

describe('status area', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('messages expire with their state; seconds; the legend', async () => {
    const { page, errors } = await openFresh(app, '?backend=foo');
    assert.equal(await page.locator('#status').count(), 0, 'one status area (the old line under the view is gone)');
    const gen = () => page.evaluate(() => window.__multiact.genStatus());
    assert.match((await gen()).notice, /\?backend="foo" is not "wasm" or "webgpu"/);
    assert.match((await page.evaluate(() => window.__multiact.status())).text, /rest pose/);
    // stand then kick: a pair the bundled model never saw in training, real or synthesized (its
    // manifest's pairs_seen; bow -> kick is synthesized since 2026-12-25)
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    await page.locator('.palette-chip').nth(labels.indexOf('stand')).click();
    await page.locator('.palette-chip').nth(labels.indexOf('kick')).click();
    await waitGenerated(page, 2, 300_000);
    assert.equal((await page.evaluate(() => window.__multiact.status())).text, '', 'the rest-pose message outlived the motion');
    assert.match((await gen()).text, /^All 2 actions generated: [\d.]+ s of motion\.$/);
    assert.equal(await page.locator('.seg-transition.unseen').count(), 1);
    assert.match(await page.locator('.timeline-legend').innerText(), /^\? never seen in training: the model guesses this transition/);
    assert.match(await page.locator('.seg-info').first().innerText(), /^[\d.]+ s/);
    assert.match(await page.locator('.seg-chip').first().getAttribute('title'), /\d+ frames at 20 fps/);
    // an action's message (share link, export: the same topic) ends with the next edit
    await page.locator('.tb-share').click();
    await page.waitForFunction(() => /^Share link/.test(window.__multiact.genStatus().text), null, { timeout: 30_000 });
    await page.locator('.tb-clear').click();
    const after = (await gen()).text;
    assert.doesNotMatch(after, /Share link|generated/, `after Clear the status still says "${after}"`);
    assert.equal(await page.locator('.timeline-legend').isVisible(), false);
    assert.deepEqual(errors, []);
  });

  it('a broken v1 link says so (not "version 1 is not supported")', async () => {
    const { page, errors } = await openFresh(app, '#v1e999.');
    const st = await page.evaluate(() => window.__multiact.genStatus());
    assert.match(st.notice, /"#v1e999\." is not a v1 link \(it should start #v1\. and go on with the data\)/);
    assert.deepEqual(errors, []);
  });
});
