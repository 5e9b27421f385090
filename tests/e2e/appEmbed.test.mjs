/**
 * Embed mode in an iframe on a host page of another origin: minimal chrome, autoplay, generation
 * without cross-origin isolation, the postMessage API (play, pause, setTimeline; ready, stepDone,
 * error) and its origin allow-list. Also keyboard-only building of the timeline.
 */
import assert from 'node:assert/strict';
import http from 'node:http';
import { after, before, describe, it } from 'node:test';
import { startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';


function hostPage(appUrl, hash) {
  const a = `${appUrl}?embed=1${hash}`;
  const b = `${appUrl}?embed=1&origins=http://other.example${hash}`;
  return `<!doctype html><html><body><h1>Course page</h1>
<iframe id="a" src="${a}" width="640" height="420"></iframe>
<iframe id="b" src="${b}" width="320" height="240"></iframe>
<script>
  window.events = [];
  addEventListener('message', (e) => {
    const from = e.source === document.getElementById('a').contentWindow ? 'a' : e.source === document.getElementById('b').contentWindow ? 'b' : '?';
    window.events.push({ from, origin: e.origin, data: e.data });
  });
  window.send = (id, msg) => document.getElementById(id).contentWindow.postMessage(msg, '*');
</script></body></html>`;
}

describe('embed', { timeout: 400_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1100, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('keyboard builds a timeline; the embed plays it in an iframe and obeys its host only', async (t) => {
    const { page, errors } = await openFresh(app);
    // Keyboard only: focus the first palette chip, Enter adds it; ArrowRight to the next (the palette is
    // one Tab stop with a roving tabindex), Enter again.
    await page.locator('.palette-chip').first().focus();
    await page.keyboard.press('Enter');
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('Enter');
    await waitGenerated(page, 2);
    // On the timeline: Alt+ArrowRight moves the selected (last added) chip... it is last; move it left.
    await page.locator('.seg-chip').nth(1).focus();
    await page.keyboard.press('Alt+ArrowLeft');
    const order = await page.evaluate(() => window.__multiact.timeline().segments.map((s) => s.label));
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    assert.deepEqual(order, [labels[1], labels[0]]);
    await waitGenerated(page, 2);
    const hash = new URL(await page.evaluate(() => window.__multiact.shareUrl())).hash;
    const want = await page.evaluate(() => window.__multiact.frames());
    await page.close();

    // The host page: another origin (another loopback port, so Chromium's local-network rules
    // allow the frame), served by a plain server of the test's own.
    const server = http.createServer((req, res) => { res.writeHead(200, { 'content-type': 'text/html' }); res.end(hostPage(app.url, hash)); });
    await new Promise((r) => server.listen(0, '127.0.0.1', r));
    t.after(() => server.close());
    const HOST = `http://127.0.0.1:${server.address().port}`;
    const host = await app.open('?demo=0', { waitReady: false }).then((r) => r.page);
    await host.goto(`${HOST}/course.html`, { waitUntil: "domcontentloaded" });
    await host.waitForFunction(() => window.events.some((e) => e.from === 'a' && e.data.type === 'multiact:ready'), null, { timeout: 60_000 });
    await host.waitForFunction(() => window.events.some((e) => e.from === 'a' && e.data.type === 'multiact:stepDone' && e.data.index === e.data.total - 1), null, { timeout: 120_000 });
    const frameA = host.frames().find((f) => f.url().includes('embed=1') && !f.url().includes('origins='));
    const frameB = host.frames().find((f) => f.url().includes('origins='));
    assert.ok(frameA && frameB);
    assert.equal(await frameA.evaluate(() => crossOriginIsolated), false, 'the embed runs without cross-origin isolation');
    assert.equal(await frameA.locator('.palette-panel').isVisible(), false, 'no palette in embed mode');
    assert.equal(await frameA.locator('.tb-embed').isVisible(), true, 'embed code button shown');
    assert.ok(await frameA.evaluate(() => window.__multiact.playing()), 'autoplay');
    assert.ok(await frameA.evaluate(() => window.__multiact.viewer.loop), 'loop');
    const got = await frameA.evaluate(() => window.__multiact.frames());
    assert.equal(got.length, want.length);
    let maxDiff = 0;
    for (let i = 0; i < got.length; i++) maxDiff = Math.max(maxDiff, Math.abs(got[i] - want[i]));
    const info = await frameA.evaluate(() => window.__multiact.app.client.info);
    t.diagnostic(`embed: ${info.backend}, ${info.threads} thread(s); max |embed - full page| over ${got.length / 315} frames = ${maxDiff}`);
    assert.ok(maxDiff < 1e-3, `embed frames differ from the page's by ${maxDiff}`);
    await app.screenshot(host, 'app-embed-host');

    // API: pause/play from the allowed host; the other iframe ignores it (host not in its allow-list).
    await host.evaluate(() => { window.send('a', { type: 'multiact:pause' }); window.send('b', { type: 'multiact:pause' }); });
    await frameA.waitForFunction(() => !window.__multiact.playing(), null, { timeout: 5_000 });
    await host.waitForTimeout(300);
    assert.equal(await frameB.evaluate(() => window.__multiact.playing()), true, 'b obeyed a host outside its allow-list');
    assert.equal(await host.evaluate(() => window.events.filter((e) => e.from === 'b').length), 0, 'b sent events to a host it does not allow');
    await host.evaluate(() => window.send('a', { type: 'multiact:play' }));
    await frameA.waitForFunction(() => window.__multiact.playing(), null, { timeout: 5_000 });
    await host.evaluate(() => window.send('a', { type: 'bogus<script>' }));
    await host.waitForFunction(() => window.events.some((e) => e.data.type === 'multiact:error' && /unknown message type/.test(e.data.message)), null, { timeout: 5_000 });
    // setTimeline with one chip from the first one's link: the embed regenerates and reports it.
    const before = await host.evaluate(() => window.events.length);
    await host.evaluate((l) => window.send('a', { type: 'multiact:setTimeline', timeline: { version: 1, modelId: 'x', segments: [{ label: l, duration: 30, seed: 7 }] } }), labels[0]);
    await frameA.waitForFunction(() => window.__multiact.timeline().segments.length === 1 && window.__multiact.idle(), null, { timeout: 60_000 });
    const after = await host.evaluate((n) => window.events.slice(n).map((e) => e.data.type), before);
    assert.ok(after.includes('multiact:stepDone'), `events after setTimeline: ${after}`);
    assert.ok(after.includes('multiact:error'), 'the model-id mismatch is reported');
    assert.deepEqual(errors, []);
  });
});
