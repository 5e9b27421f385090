/**
 * Filmstrip of one timeline (issue #15): stand -> wave -> walk -> bow -> run -> kick -> stand, generated
 * in the BUILT app from the bundled models, shown AS GENERATED (finishing off: the model's own seams).
 * One row per step, side view (camera fixed to the side of the world, following the pelvis):
 *   seam - 1 (the last frame of the previous step), the first generated frame, seam + 4, mid-action,
 *   the last frame of the step; the row's label gives the seam jump (mean joint, cm), the pelvis travel
 *   over the step's action (m) and the highest ankle lift above its lowest level in the step (cm).
 * Writes timeline-filmstrip.png and timeline-filmstrip.json (the same figures) into the out folder.
 * Run: node tests/e2e/timelineFilmstrip.mjs [outDir] [label,label,...] [--finished]   (default
 *   reports/screens and the timeline above; another list, e.g. walk,wave-right-hand,bow,kick,run, puts
 *   ACTOR's first step on a walk; --finished shows and measures the page's default, finishing on, and
 *   writes timeline-filmstrip-finished.{png,json})
 */
import fs from 'node:fs';
import path from 'node:path';
import { frames, loadFinishCpu, ROOT, startApp } from './harness.mjs';
import { openFresh, replaceWithLabels, waitGenerated } from './appHelpers.mjs';

const finished = process.argv.includes('--finished');
const args = process.argv.slice(2).filter((a) => a !== '--finished');
const OUT = path.resolve(args[0] ?? path.join(ROOT, 'reports/screens'));
const NAME = finished ? 'timeline-filmstrip-finished' : 'timeline-filmstrip';
fs.mkdirSync(OUT, { recursive: true });
const manifest = JSON.parse(fs.readFileSync(path.join(ROOT, 'public/models/manifest.json'), 'utf8'));
const want = args[1] ? args[1].split(',') : ['stand', 'wave-right-hand', 'walk', 'bow', 'run', 'kick', 'stand'];
const missing = want.filter((l) => !manifest.labels.includes(l));
if (missing.length) throw new Error(`timelineFilmstrip: the bundle lacks labels ${missing.join(', ')}`);

const { mod, bodyBytes } = await loadFinishCpu('multiact-timeline-filmstrip');

const app = await startApp({ viewport: { width: 1280, height: 860 } });
try {
  const { page, errors } = await openFresh(app);
  await replaceWithLabels(page, want, 1500);
  await waitGenerated(page, want.length, 600_000);
  await page.addStyleTag({ content: '#now, .model-bar { visibility: hidden !important; }' });
  // full quality, as a GPU draws it (with software WebGL the viewer waits to be asked)
  await page.evaluate(() => window.__multiact.viewer.enhance());
  await page.waitForFunction(() => window.__multiact.viewer.isEnhanced, null, { timeout: 90_000 });
  await page.evaluate((raw) => window.__multiact.setFinish({ seams: true, ground: true, feet: true, asGenerated: raw }), !finished);
  const spans = await page.evaluate(() => {
    let start = 0;
    return window.__multiact.app.loop.results().map((x) => { const s = { start, action: start + x.transLen, end: start + x.transLen + x.currLen }; start = s.end; return s; });
  });
  const shown = new Float32Array(await page.evaluate((f) => (f ? window.__multiact.frames() : window.__multiact.rawFrames()), finished));
  const P = mod.jointPositions(bodyBytes, shown); // (T, 52, 3) flat, Z up
  const J = (t, j) => [P[t * 156 + 3 * j], P[t * 156 + 3 * j + 1], P[t * 156 + 3 * j + 2]];
  const three = ([x, y, z]) => [x, z, -y];
  const jump = (s) => { let d = 0; for (let j = 0; j < 22; j++) { const a = J(s - 1, j), b = J(s, j); d += Math.hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]); } return 100 * d / 22; };
  const figures = spans.map((sp, i) => {
    const p0 = J(sp.action, 0), p1 = J(sp.end - 1, 0);
    let lift = 0;
    for (const a of [7, 8]) {
      let lo = Infinity, hi = -Infinity;
      for (let t = sp.start; t < sp.end; t++) { const z = J(t, a)[2]; lo = Math.min(lo, z); hi = Math.max(hi, z); }
      lift = Math.max(lift, hi - lo);
    }
    return { step: i + 1, label: want[i], seam_jump_cm: i === 0 ? null : +jump(sp.start).toFixed(2),
      action_pelvis_travel_m: +Math.hypot(p1[0] - p0[0], p1[1] - p0[1]).toFixed(3), ankle_lift_cm: +(100 * lift).toFixed(1) };
  });
  const shoot = async (f) => {
    const pel = three(J(f, 0));
    await page.evaluate(([f, target]) => {
      const v = window.__multiact.viewer;
      v.pause();
      v.follow = false;
      v.seek(f);
      v.rig.controls.target.set(...target);
      v.rig.camera.position.set(target[0] + 3.4, target[1] - 0.1, target[2]); // from the world +x side
      v.rig.controls.update();
    }, [f, [pel[0], 0.85, pel[2]]]);
    await frames(page, 4);
    const box = await page.locator('#stage').boundingBox();
    return (await page.screenshot({ clip: { x: box.x + (box.width - 220) / 2, y: box.y + (box.height - 400) / 2, width: 220, height: 400 } })).toString('base64');
  };
  const rows = [];
  for (let i = 0; i < spans.length; i++) {
    const sp = spans[i];
    const picks = i === 0
      ? [[sp.start, 'first frame'], [sp.start + 4, '+4'], [Math.floor((sp.start + sp.end) / 2), 'mid'], [sp.end - 1, 'last']]
      : [[sp.start - 1, 'seam-1'], [sp.start, 'seam'], [sp.start + 4, 'seam+4'], [Math.floor((sp.action + sp.end) / 2), 'mid-action'], [sp.end - 1, 'last']];
    const tiles = [];
    for (const [f, tag] of picks) tiles.push({ label: `${tag} (${f})`, img: await shoot(f) });
    const fg = figures[i];
    rows.push({ title: `${i + 1}. ${want[i]}${fg.seam_jump_cm === null ? ' (ACTOR)' : `: seam jump ${fg.seam_jump_cm} cm`}, pelvis travel ${fg.action_pelvis_travel_m} m, ankle lift ${fg.ankle_lift_cm} cm`, tiles });
  }
  const png = await page.evaluate(async ([rows, heading]) => {
    const load = (s) => new Promise((res, rej) => { const i = new Image(); i.onload = () => res(i); i.onerror = rej; i.src = `data:image/png;base64,${s}`; });
    const tw = 220, th = 400, head = 30, lab = 40;
    const c = document.createElement('canvas');
    c.width = tw * 5; c.height = head + rows.length * (th + lab);
    const g = c.getContext('2d');
    g.fillStyle = '#fff'; g.fillRect(0, 0, c.width, c.height);
    g.fillStyle = '#222'; g.font = '16px sans-serif';
    g.fillText(heading, 8, 20);
    for (let r = 0; r < rows.length; r++) {
      const y = head + r * (th + lab);
      g.fillStyle = '#111'; g.font = '13px sans-serif'; g.fillText(rows[r].title, 6, y + 15);
      for (let k = 0; k < rows[r].tiles.length; k++) {
        const x = k * tw;
        g.drawImage(await load(rows[r].tiles[k].img), x, y + lab, tw, th);
        g.strokeStyle = '#ccc'; g.strokeRect(x + 0.5, y + lab + 0.5, tw - 1, th - 1);
        g.fillStyle = '#555'; g.fillText(rows[r].tiles[k].label, x + 6, y + 33);
      }
    }
    return c.toDataURL('image/png').split(',')[1];
  }, [rows, `${want.join(' -> ')}, ${finished ? 'finished (the page default: seams, ground, feet)' : 'as generated (no finishing)'}, side view`]);
  fs.writeFileSync(path.join(OUT, `${NAME}.png`), Buffer.from(png, 'base64'));
  fs.writeFileSync(path.join(OUT, `${NAME}.json`), JSON.stringify({ labels: want, bundle: manifest.id, finished, figures }, null, 1) + '\n');
  console.log(JSON.stringify(figures));
  await page.evaluate(() => window.__multiact.setFinish({ seams: true, ground: true, feet: true, asGenerated: false }));
  if (errors.length) throw new Error(`timelineFilmstrip: page errors: ${errors.join('; ')}`);
} finally {
  await app.close();
}
