/**
 * Rebuilds the web app manifest's PNG icons from public/icons/icon.svg with headless Chromium:
 *   node scripts/icons.mjs   ->  public/icons/icon-192.png, icon-512.png, icon-maskable-512.png
 * The maskable icon draws the same art inside the central 80 % (the safe zone) on the icon's
 * background colour, so a launcher's circle or squircle mask never cuts into it.
 */
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { CHROMIUM, CHROMIUM_ARGS } from '../tests/e2e/harness.mjs';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const DIR = path.join(ROOT, 'public/icons');
const svg = fs.readFileSync(path.join(DIR, 'icon.svg'), 'utf8');
const src = `data:image/svg+xml;base64,${Buffer.from(svg).toString('base64')}`;
const { chromium } = await import('playwright-core');
const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
try {
  const page = await browser.newPage();
  for (const [name, size, maskable] of [['icon-192.png', 192, false], ['icon-512.png', 512, false], ['icon-maskable-512.png', 512, true]]) {
    await page.setViewportSize({ width: size, height: size });
    const inner = maskable ? Math.round(size * 0.8) : size;
    await page.setContent(`<html><body style="margin:0;background:${maskable ? '#1b2433' : 'transparent'};display:grid;place-items:center;width:${size}px;height:${size}px">
      <img src="${src}" width="${inner}" height="${inner}"></body></html>`);
    await page.waitForFunction(() => document.images[0].complete);
    await page.screenshot({ path: path.join(DIR, name), omitBackground: !maskable });
    process.stdout.write(`wrote public/icons/${name}\n`);
  }
} finally {
  await browser.close();
}
