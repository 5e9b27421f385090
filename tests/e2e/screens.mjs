/**
 * Writes the viewer screenshots committed under reports/screens/ from the BUILT page:
 *   tpose-front.png, tpose-side.png (rest pose), walk-posed.png (a frame of the walk fixture,
 *   three-quarter view), closeup-shadow.png (close-up: shading, normals, self-shadow), page.png,
 *   walk-far.png (about 14 m from the origin: floor, shadow and follow camera still with the body).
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
  // A long walk (the fixture repeated 12 times, each copy shifted on by the distance it covers):
  // at ~14 m from the origin the floor, the shadow and the follow camera must still be with the body.
  await page.evaluate(async () => {
    const v = window.__multiact.viewer;
    const one = v.frames.slice();
    const n = one.length / 315;
    const dy = one[(n - 1) * 315 + 313] - one[313] + (one[(n - 1) * 315 + 313] - one[(n - 2) * 315 + 313]);
    const all = new Float32Array(one.length * 12);
    for (let k = 0; k < 12; k++) {
      all.set(one, k * one.length);
      for (let f = 0; f < n; f++) all[k * one.length + f * 315 + 313] += k * dy;
    }
    v.setMotion({ fps: 20, numFrames: 12 * n, frames: all }, { autoplay: false, startFrame: 12 * n - 12 });
    v.follow = true;
    v.loop = false;
    v.resetCamera();
    v.play();
    await new Promise((r) => setTimeout(r, 1500));
    v.pause();
    const p = v.skinnedBody.bones[0].position;
    return `frame ${v.frame + 1}/${v.numFrames}, pelvis at world (${p.x.toFixed(2)}, ${p.y.toFixed(2)}, ${p.z.toFixed(2)}) m`;
  }).then((s) => console.log('walk-far:', s));
  await shot('walk-far.png');
  if (errors.length) { console.error('page errors:', errors); process.exitCode = 1; }
} finally {
  await app.close();
}
