/**
 * Writes the issue #19 screenshots under reports/screens/ from the BUILT page (headless chromium):
 *   ux-desktop-first-load.png (1280 x 800, a fresh visit), ux-phone-inspector.png (390 x 844, touch,
 *   two chips, the inspector's bottom sheet open), ux-phone-menu.png (the menu open).
 * Run: node tests/e2e/uxShots.mjs
 */
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';

const OUT = path.join(ROOT, 'reports/screens');
fs.mkdirSync(OUT, { recursive: true });
const write = async (page, name) => {
  await page.screenshot({ path: path.join(OUT, name) });
  console.log('wrote', path.join('reports/screens', name));
};

const desk = await startApp({ viewport: { width: 1280, height: 800 } });
try {
  const { page, errors } = await openFresh(desk);
  await page.waitForTimeout(1500);
  await write(page, 'ux-desktop-first-load.png');
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
} finally {
  await desk.close();
}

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
