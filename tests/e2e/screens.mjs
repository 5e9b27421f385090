/**
 * Writes the viewer screenshots committed under reports/screens/ from the BUILT page:
 *   tpose-front.png, tpose-side.png (rest pose), walk-posed.png (a frame of the walk fixture,
 *   three-quarter view), closeup-shadow.png (close-up: shading, normals, self-shadow), page.png.
 * Run: node tests/e2e/screens.mjs   (builds if sources are newer than dist/)
 */
import fs from 'node:fs';
import path from 'node:path';
import { dropFile, frames, ROOT, startApp } from './harness.mjs';

const OUT = path.join(ROOT, 'reports/screens');
fs.mkdirSync(OUT, { recursive: true });
const app = await startApp({ viewport: { width: 1280, height: 860 } });
try {
  const { page, errors } = await app.open();
  const stage = page.locator('#stage');
  const shot = async (name) => {
    await frames(page, 4);
    await stage.screenshot({ path: path.join(OUT, name) });
    console.log('wrote', path.join('reports/screens', name));
  };
  await page.evaluate(() => window.__multiact.view('front'));
  await shot('tpose-front.png');
  await page.evaluate(() => window.__multiact.view('side'));
  await shot('tpose-side.png');
  await page.screenshot({ path: path.join(OUT, 'page.png') });
  await dropFile(page, '#stage', fs.readFileSync(path.join(ROOT, 'tests/fixtures/amass_walk_30fps.npz')), 'walk.npz');
  await page.waitForFunction(() => window.__multiact.numFrames() > 0);
  await page.evaluate(() => { const v = window.__multiact.viewer; v.pause(); v.seek(7); v.view('three-quarter'); });
  await shot('walk-posed.png');
  await page.evaluate(() => {
    const v = window.__multiact.viewer;
    const t = v.rig.controls.target;
    v.rig.camera.position.set(t.x + 0.8, t.y + 0.75, t.z + 0.9);
    v.rig.controls.target.set(t.x, t.y + 0.45, t.z);
    v.rig.controls.update();
  });
  await shot('closeup-shadow.png');
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
} finally {
  await app.close();
}
