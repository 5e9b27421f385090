/**
 * Writes the issue #19 screenshots under reports/screens/ from the BUILT page (headless chromium):
 *   ux-desktop-first-load.png (1280 x 800, a fresh visit: the demo timeline playing),
 *   ux-timeline-60s.png (1280 x 800, a 20-chip timeline played at 60 s), ux-phone-inspector.png (390 x 844, touch,
 *   two chips, the inspector's bottom sheet open), ux-phone-menu.png (the menu open).
 * Run: node tests/e2e/uxShots.mjs [first-load] [timeline] [phone]   (none named: all of them)
 */
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, startApp } from './harness.mjs';
import { appReady, openFresh, waitGenerated } from './appHelpers.mjs';

const OUT = path.join(ROOT, 'reports/screens');
fs.mkdirSync(OUT, { recursive: true });
const write = async (page, name) => {
  await page.screenshot({ path: path.join(OUT, name), timeout: 120_000 }); // (slow under load)
  console.log('wrote', path.join('reports/screens', name));
};

const named = process.argv.slice(2);
const want = (k) => named.length === 0 || named.includes(k);

if (want('first-load') || want('timeline')) {
const desk = await startApp({ viewport: { width: 1280, height: 800 } });
try {
  if (want('first-load')) {
  // a first visit (the test browser's fresh profile): the demo timeline plays
  const { page, errors } = await desk.open();
  await appReady(page, 120_000);
  await page.waitForFunction(() => window.__multiact.numFrames() > 40, null, { timeout: 300_000 });
  await page.waitForTimeout(1500);
  await write(page, 'ux-desktop-first-load.png');
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
  }
  if (want('timeline')) {
  // the timeline at 60 s of a 20-chip timeline (it follows the playhead)
  const p2 = (await openFresh(desk)).page;
  const labels = ['walk', 'wave-right-hand', 'bow', 'kick', 'raise-up-both-hands', 'call', 'guide', 'dance-short', 'punch', 'stand'];
  for (let k = 0; k < 20; k++) {
    await p2.locator(`.palette-chip[data-label="${labels[k % labels.length]}"]`).focus();
    await p2.keyboard.press('Enter');
  }
  await waitGenerated(p2, 20, 900_000);
  await p2.evaluate(() => { window.__multiact.viewer.play(); window.__multiact.viewer.seek(1200); });
  await p2.waitForTimeout(600);
  await write(p2, 'ux-timeline-60s.png');
  }
} finally {
  await desk.close();
}
}

if (want('phone')) {
const phone = await startApp({ viewport: { width: 390, height: 844 }, touch: true });
try {
  const { page, errors } = await openFresh(phone);
  const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
  await page.locator('.palette-chip').nth(labels.indexOf('walk')).tap();
  await page.locator('.palette-chip').nth(labels.indexOf('wave-right-hand')).tap();
  await waitGenerated(page, 2, 300_000);
  await page.locator('.seg-chip').nth(1).tap();
  await page.waitForTimeout(500);
  await write(page, 'ux-phone-inspector.png');
  await page.locator('.insp-close').tap();
  await page.locator('#menu-toggle').tap();
  await write(page, 'ux-phone-menu.png');
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
} finally {
  await phone.close();
}
}
