/**
 * Close-ups of the waist in MACVAE-generated frames (built app): the check for a twisted spine
 * (spine1/spine2 turned about their own bone axis), which joint positions and so the metrics cannot
 * see but linear blend skinning shows as a pinched waist. Five chips are dragged onto the timeline
 * (walk, wave-right-hand, bow, raise-up-both-hands, walk); after generation, frames at 50% and 70% of
 * the sequence (all in MACVAE steps) are shot front and side, the camera 1.1 m from spine1.
 * Run: node tests/e2e/waistShots.mjs [outDir]   (default reports/screens; writes waist-<frame>-<view>.png)
 * `python -m export joint-angles` measures the same thing in numbers.
 */
import fs from 'node:fs';
import path from 'node:path';
import { frames, ROOT, startApp } from './harness.mjs';
import { dragChip, openFresh, waitGenerated } from './appHelpers.mjs';

const OUT = path.resolve(process.argv[2] ?? path.join(ROOT, 'reports/screens'));
const LABELS = ['walk', 'wave-right-hand', 'bow', 'raise-up-both-hands', 'walk'];
fs.mkdirSync(OUT, { recursive: true });
const app = await startApp({ viewport: { width: 1280, height: 860 } });
try {
  const { page, errors } = await openFresh(app);
  for (const l of LABELS) await dragChip(page, l);
  await waitGenerated(page, LABELS.length, 300_000);
  const n = await page.evaluate(() => window.__multiact.numFrames());
  const spans = await page.evaluate(() => window.__multiact.app.spans?.map((s) => [s.start, s.end]) ?? null);
  console.log(`${n} frames; segments ${LABELS.join(', ')}${spans ? `; spans ${JSON.stringify(spans)}` : ''}`);
  for (const frac of [0.5, 0.7]) {
    const f = Math.floor(n * frac);
    for (const side of ['front', 'side']) {
      await page.evaluate(([f, side]) => {
        const v = window.__multiact.viewer;
        v.pause();
        v.seek(f);
        v.view(side);
        const spine1 = v.skinnedBody.bones[3];
        const p = spine1.getWorldPosition(spine1.position.clone());
        const dir = v.rig.camera.position.clone().sub(v.rig.controls.target).normalize().multiplyScalar(1.1);
        v.rig.controls.target.copy(p);
        v.rig.camera.position.copy(p).add(dir);
        v.rig.controls.update();
      }, [f, side]);
      await frames(page, 4);
      const file = path.join(OUT, `waist-${String(f).padStart(3, '0')}-${side}.png`);
      await page.locator('#stage').screenshot({ path: file });
      console.log('wrote', path.relative(ROOT, file));
    }
  }
  if (errors.length) throw new Error(`waistShots: page errors: ${errors.join('; ')}`);
} finally {
  await app.close();
}
