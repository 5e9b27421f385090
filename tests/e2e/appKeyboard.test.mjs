/**
 * Keyboard only: a skip link, one Tab stop for the palette and one for the timeline (arrow keys
 * within), focus that stays on a moved chip (Alt+Left and Alt+Right), no Tab stop without a visible
 * element (hidden file inputs); and axe-core with no serious or critical violation, on the desktop
 * page (empty, then with chips and the inspector) and on the phone layout with its sheet open.
 * Run: node --test tests/e2e/appKeyboard.test.mjs
 */
import assert from 'node:assert/strict';
import path from 'node:path';
import { after, before, describe, it } from 'node:test';
import { ROOT, startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

const AXE = path.join(ROOT, 'node_modules/axe-core/axe.min.js');

/** axe-core's serious and critical violations, one line each (rule, impact, first targets). */
async function axeSerious(page) {
  if (!(await page.evaluate(() => typeof window.axe !== 'undefined'))) await page.addScriptTag({ path: AXE });
  const violations = await page.evaluate(async () => (await window.axe.run(document, { resultTypes: ['violations'] })).violations
    .map((v) => ({ id: v.id, impact: v.impact, help: v.help, targets: v.nodes.slice(0, 3).map((n) => n.target.join(' ')) })));
  return violations.filter((v) => v.impact === 'serious' || v.impact === 'critical').map((v) => `${v.id} (${v.impact}): ${v.help} at ${v.targets.join(', ')}`);
}

/** What has focus: tag, classes, data-id/label, whether it shows on screen. */
const focused = (page) => page.evaluate(() => {
  const e = document.activeElement;
  if (!e || e === document.body) return { what: 'body', visible: false };
  const r = e.getBoundingClientRect();
  return {
    what: `${e.tagName.toLowerCase()}${e.type ? `[${e.type}]` : ''}.${[...e.classList].join('.')}`,
    id: e.closest('.seg')?.dataset.id ?? null, label: e.dataset.label ?? null,
    visible: r.width > 2 && r.height > 2, chip: e.classList.contains('seg-chip'),
  };
});

describe('keyboard and accessibility', { timeout: 600_000 }, () => {
  let app;
  before(async () => { app = await startApp({ viewport: { width: 1280, height: 800 } }); });
  after(async () => { await app?.close(); });

  it('keyboard-only editing keeps focus on every move; one Tab stop per strip; skip link', async (t) => {
    const { page, errors } = await openFresh(app);
    const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
    // The first Tab stop is the skip link; it jumps to the palette.
    await page.keyboard.press('Tab');
    assert.match(await page.evaluate(() => document.activeElement.textContent), /Skip to the actions/);
    assert.ok((await focused(page)).visible, 'the focused skip link is shown');
    await page.keyboard.press('Enter');
    assert.equal((await focused(page)).label, labels[0]);
    assert.equal(await page.evaluate(() => location.hash), '', 'the skip link leaves the URL fragment alone');
    // Arrows within the palette; Enter adds.
    await page.keyboard.press('ArrowRight');
    await page.keyboard.press('ArrowRight');
    assert.equal((await focused(page)).label, labels[2]);
    await page.keyboard.press('Enter');
    await page.keyboard.press('End');
    assert.equal((await focused(page)).label, labels[labels.length - 1]);
    await page.keyboard.press('Enter');
    await page.keyboard.press('Home');
    await page.keyboard.press('Enter');
    const order0 = [labels[2], labels[labels.length - 1], labels[0]];
    assert.deepEqual((await page.evaluate(() => window.__multiact.timeline().segments)).map((s) => s.label), order0);
    assert.equal(await page.$$eval('.palette-chip[tabindex="0"]', (e) => e.length), 1, 'the palette is one Tab stop');

    // Tab from the palette to the timeline: a handful of stops, none of them invisible. Wait for the
    // motion first: the transport (play, frame steps, scrub) is disabled, and so out of the Tab order,
    // until the first step arrives, and a count taken before that depends on the machine's speed.
    await waitGenerated(page, 3);
    let tabs = 0;
    let f;
    const stops = [];
    do {
      await page.keyboard.press('Tab');
      tabs++;
      f = await focused(page);
      stops.push(f.what);
      assert.ok(f.visible, `Tab ${tabs} landed on ${f.what}, which is not shown`);
      assert.ok(!/input\[file\]/.test(f.what), `Tab ${tabs} landed on a hidden file input`);
    } while (!f.chip && tabs < 40);
    t.diagnostic(`palette -> timeline in ${tabs} Tabs: ${stops.join(' > ')}`);
    assert.ok(f.chip, 'Tab never reached the timeline');
    // view, camera reset, Full quality, play, previous/next frame, scrub, loop, speed, follow, the four
    // clean-up switches, the timeline's scrub strip, then the chip: 16 (it was 35 before issue #19).
    assert.ok(tabs <= 16, `${tabs} Tabs from the palette to the timeline: ${stops.join(' > ')}`);
    assert.equal(new Set(stops).size + 4 - 1, stops.length, `each stop but the clean-up switches is met once: ${stops.join(' > ')}`);

    // Arrows within the timeline; Alt+Right and Alt+Left move the chip and keep focus on it.
    const segs = () => page.evaluate(() => window.__multiact.timeline().segments);
    const ids = (await segs()).map((s) => s.id);
    assert.equal(f.id, ids[2], 'Tab lands on the selected chip (the one added last)');
    await page.keyboard.press('Home');
    assert.equal((await focused(page)).id, ids[0]);
    await page.keyboard.press('ArrowRight');
    assert.equal((await focused(page)).id, ids[1]);
    await page.keyboard.press('Alt+ArrowRight');
    assert.deepEqual((await segs()).map((s) => s.id), [ids[0], ids[2], ids[1]]);
    assert.equal((await focused(page)).id, ids[1], 'focus left the chip moved right');
    await page.keyboard.press('Alt+ArrowLeft');
    assert.deepEqual((await segs()).map((s) => s.id), ids);
    assert.equal((await focused(page)).id, ids[1], 'focus left the chip moved left');
    await page.keyboard.press('Alt+ArrowLeft');
    assert.deepEqual((await segs()).map((s) => s.id), [ids[1], ids[0], ids[2]]);
    assert.equal((await focused(page)).id, ids[1], 'focus left the chip moved to the front');
    // ...so the next key acts on it.
    const d0 = (await segs())[0].duration;
    await page.keyboard.press('+');
    assert.equal((await segs())[0].duration, d0 + 10);
    assert.equal((await focused(page)).id, ids[1]);
    assert.equal(await page.$$eval('.seg-chip[tabindex="0"]', (e) => e.length), 1, 'the timeline is one Tab stop');
    // Delete moves focus to the next chip; undo brings the chip back.
    await page.keyboard.press('Delete');
    assert.equal((await segs()).length, 2);
    assert.equal((await focused(page)).id, ids[0]);
    await page.keyboard.press('Control+z');
    assert.equal((await segs()).length, 3);
    // The skip link to the timeline lands on its Tab stop.
    await page.focus('.skip-links a[data-skip="palette"]');
    await page.keyboard.press('Tab');
    assert.match(await page.evaluate(() => document.activeElement.textContent), /Skip to the timeline/);
    await page.keyboard.press('Enter');
    assert.ok((await focused(page)).chip, 'the skip link lands on a chip');

    // The whole Tab cycle: no stop on a hidden input, every stop visible.
    await page.focus('.skip-links a[data-skip="palette"]');
    const seen = [];
    for (let k = 0; k < 80; k++) {
      await page.keyboard.press('Tab');
      const g = await focused(page);
      if (g.what === 'body' || /skip-links|^a\.$/.test(g.what) && k > 2) break;
      seen.push(g.what);
      assert.ok(g.visible && !/input\[file\]/.test(g.what), `Tab stop ${k + 1} (${g.what}) is not shown`);
    }
    t.diagnostic(`${seen.length} Tab stops on the page with 3 chips`);
    assert.deepEqual(errors, []);
  });

  it('axe-core: no serious or critical violation (desktop, empty and edited)', async (t) => {
    const { page, errors } = await openFresh(app);
    assert.deepEqual(await axeSerious(page), [], 'fresh page');
    for (const k of [0, 4, 2]) await page.locator('.palette-chip').nth(k).click();
    await waitGenerated(page, 3);
    await page.locator('.seg-chip').nth(1).click();
    assert.deepEqual(await axeSerious(page), [], 'three chips, inspector open');
    t.diagnostic('desktop: 0 serious/critical');
    assert.deepEqual(errors, []);
  });

  it('axe-core: no serious or critical violation (phone, sheet and menu open)', async () => {
    const phone = await startApp({ viewport: { width: 390, height: 844 }, touch: true });
    try {
      const { page, errors } = await openFresh(phone);
      await page.locator('.palette-chip').nth(0).tap();
      await page.locator('.palette-chip').nth(1).tap();
      await waitGenerated(page, 2);
      await page.locator('.seg-chip').nth(1).tap();
      assert.deepEqual(await axeSerious(page), [], 'phone, sheet open');
      await page.locator('.insp-close').tap();
      await page.locator('#menu-toggle').tap();
      assert.deepEqual(await axeSerious(page), [], 'phone, menu open');
      assert.deepEqual(errors, []);
    } finally {
      await phone.close();
    }
  });
});
