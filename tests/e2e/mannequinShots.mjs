/**
 * Writes the issue #19.7 screenshots under reports/screens/ from the BUILT page (headless chromium,
 * 1280 x 800, a first visit: the demo timeline generating and playing on the default body):
 *   ux-mannequin.png (the page), ux-mannequin-close.png (the body's screen box, front view, mid-motion).
 * Run: node tests/e2e/mannequinShots.mjs
 */
import fs from 'node:fs';
import path from 'node:path';
import { ROOT, startApp } from './harness.mjs';
import { appReady, waitGenerated } from './appHelpers.mjs';

const OUT = path.join(ROOT, 'reports/screens');
fs.mkdirSync(OUT, { recursive: true });

const desk = await startApp({ viewport: { width: 1280, height: 800 } });
try {
  const { page, errors } = await desk.open(); // a fresh profile: the demo timeline, the default body
  await appReady(page, 120_000);
  const name = await page.evaluate(() => window.__multiact.bodyName());
  if (name !== 'makehuman-cc0-mannequin') throw new Error(`mannequinShots: the page opened on body "${name}"`);
  await waitGenerated(page, 3, 600_000);
  // as it plays (the demo loops)
  const n = await page.evaluate(() => window.__multiact.numFrames());
  await page.waitForTimeout(800);
  await page.screenshot({ path: path.join(OUT, 'ux-mannequin.png'), timeout: 120_000 });
  console.log('wrote reports/screens/ux-mannequin.png at frame', await page.evaluate(() => window.__multiact.frame()), 'of', n);
  await page.evaluate((f) => { const v = window.__multiact.viewer; v.pause(); v.seek(f); v.view('front'); }, Math.round(n * 0.55));
  // (the camera glides to the view: wait until the body's screen box holds still)
  let box = null;
  for (let k = 0; k < 20; k++) {
    await page.waitForTimeout(500);
    const b = await page.evaluate(() => window.__multiact.bodyScreenBox());
    if (box && b && Math.abs(b.x - box.x) < 1 && Math.abs(b.height - box.height) < 1) break;
    box = b;
  }
  const canvas = await page.locator('canvas.viewer-canvas').boundingBox(); // (the box is canvas-relative)
  const pad = 30;
  const clip = { x: Math.max(0, canvas.x + box.x - pad), y: Math.max(0, canvas.y + box.y - pad), width: box.width + 2 * pad, height: box.height + 2 * pad };
  await page.screenshot({ path: path.join(OUT, 'ux-mannequin-close.png'), clip, timeout: 120_000 });
  console.log('wrote reports/screens/ux-mannequin-close.png', JSON.stringify(clip));
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
} finally {
  await desk.close();
}
