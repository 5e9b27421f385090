/** Helpers for the timeline app's end-to-end tests (drag chips, wait for generation). */
import { hookReady, waitMs } from './harness.mjs';

/** Drags palette chip `label` onto the timeline at its end (pointer events, like a mouse user). */
export async function dragChip(page, label) {
  const src = await page.locator(`.palette-chip[data-label="${label}"]`).boundingBox();
  const dst = await page.locator('.timeline-track').boundingBox();
  // The track scrolls inside the timeline once it is longer than the view: drop at the visible end.
  const view = await page.locator('.timeline').boundingBox();
  const right = Math.min(dst.x + dst.width, view.x + view.width);
  await page.mouse.move(src.x + src.width / 2, src.y + src.height / 2);
  await page.mouse.down();
  await page.mouse.move(src.x + src.width / 2 + 20, src.y + src.height / 2 + 20, { steps: 3 });
  await page.mouse.move(right - 30, dst.y + dst.height / 2, { steps: 6 });
  await page.mouse.up();
}

/** Drags timeline chip `from` (index) to before chip `to` (index). */
export async function reorderChip(page, from, to) {
  const chips = page.locator('.seg-chip');
  const a = await chips.nth(from).boundingBox();
  const b = await chips.nth(to).boundingBox();
  await page.mouse.move(a.x + a.width / 2, a.y + a.height / 2);
  await page.mouse.down();
  await page.mouse.move(a.x + a.width / 2 - 10, a.y + a.height / 2, { steps: 2 });
  await page.mouse.move(b.x + 5, b.y + b.height / 2, { steps: 8 });
  await page.mouse.up();
}

/**
 * Replaces the timeline with one chip per label through the app's edit API: style "normal" where the
 * bundle has it, each action at its default length clamped to 40..116 - transition frames, chip i
 * seeded `seed0 + i` (the filmstrips' and the bench's fixed timelines).
 */
export async function replaceWithLabels(page, labels, seed0) {
  await page.evaluate(({ labels, seed0 }) => {
    const a = window.__multiact.app;
    const style = a.manifest.styles.includes('normal') ? 'normal' : a.manifest.styles[0] ?? '';
    const segments = labels.map((label, i) => {
      const d = a.manifest.defaultLengths[label];
      return { id: `s${i + 1}`, label, style, duration: Math.min(Math.max(d.action, 40), 116 - d.transition), seed: seed0 + i };
    });
    a.edit({ kind: 'replace', timeline: { version: 1, modelId: a.manifest.id, segments } });
  }, { labels, seed0 });
}

/** Waits until every chip of the timeline is generated; returns the wait (ms). */
export async function waitGenerated(page, n, timeout = 120_000) {
  const t0 = Date.now();
  await page.waitForFunction((k) => {
    const m = window.__multiact;
    return m.timeline().segments.length === k && m.idle();
  }, n, { timeout: waitMs(timeout) });
  return Date.now() - t0;
}

/** Waits for the app (hookReady 'appReady'), then for its palette or its error status. Also used by bench/. */
export async function appReady(page, timeout = 30_000) {
  await hookReady(page, 'appReady');
  await page.waitForFunction(() => document.querySelectorAll('.palette-chip').length > 0 || window.__multiact.genStatus().kind === 'error', null, { timeout: waitMs(timeout) });
}

/**
 * `?demo=0` added to a query ('', '?a=1', '#v1...', '?a=1#v1...'): a first visit without the demo
 * timeline (app/demo), so that a test starts from an empty timeline.
 */
export function noDemo(query = '') {
  const i = query.indexOf('#');
  const [search, hash] = i < 0 ? [query, ''] : [query.slice(0, i), query.slice(i)];
  return `${search ? `${search}&` : '?'}demo=0${hash}`;
}

/** Opens the page with an empty autosave (pages of one test browser share localStorage) and no demo timeline. */
export async function openFresh(app, query = '') {
  const { page, errors } = await app.open(noDemo(query));
  await page.evaluate(() => localStorage.clear());
  await page.reload({ waitUntil: 'load' });
  errors.length = 0; // the reload aborts the first load's requests (worker script): not errors
  await hookReady(page);
  await appReady(page);
  return { page, errors };
}
