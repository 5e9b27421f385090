/**
 * Before/after pictures of motion finishing (issue #16) from the BUILT app and its bundled models:
 * a mixed 20-step timeline (wave, walk, bow, kick, run, stand, punch, ...; the seeds of bench/finish.mjs's
 * walk) is generated in the page, then
 *   finish-seam.png        the seam finishing changed most: frames s-1, s and both overlaid, as
 *                          generated (top) and finished (bottom), camera fixed on that seam
 *   finish-foot.png        a planted foot: 3 frames 0.4 s apart overlaid, as generated (top: the foot
 *                          slides) and finished (bottom: it stays), camera at floor level
 *   finish-step.png        a foot step (a pinned foot out of the leg's reach): six frames 0.1 s apart,
 *                          as generated (the foot slides) and finished (it lifts and steps)
 *   finish-filmstrip.png   one frame of every step (mid-action), finishing on, camera low at the side
 *   finish-filmstrip-raw.png  the same frames as generated (the body sinks into the floor)
 * Run: node tests/e2e/finishShots.mjs [outDir]   (default reports/screens)
 */
import fs from 'node:fs';
import path from 'node:path';
import { frames, loadFinishCpu, ROOT, startApp } from './harness.mjs';
import { openFresh, waitGenerated } from './appHelpers.mjs';
import { labelWalk } from '../../bench/finish.mjs';

const OUT = path.resolve(process.argv[2] ?? path.join(ROOT, 'reports/screens'));
const STEPS = 20;
fs.mkdirSync(OUT, { recursive: true });
const manifest = JSON.parse(fs.readFileSync(path.join(ROOT, 'public/models/manifest.json'), 'utf8'));
// a mixed 20-step timeline (gestures, locomotion, kicks), one label change at every step
const MIXED = ['wave-right-hand', 'walk', 'bow', 'kick', 'run', 'stand', 'punch', 'walk-left', 'raise-up-both-hands', 'dash',
  'bye', 'walk-turn-right', 'slash', 'call', 'walk-back', 'guide', 'wave-both-hands', 'kick', 'walk', 'stand'];
const missing = MIXED.filter((l) => !manifest.labels.includes(l));
if (missing.length) throw new Error(`finishShots: the bundle lacks labels ${missing.join(', ')}`);
const walk = { labels: MIXED, seeds: labelWalk(manifest, STEPS, 102).seeds };

// joint positions in Node, with the same core code (bench/finish.mjs builds it)
const { mod, bodyBytes } = await loadFinishCpu('multiact-finish-shots');

const app = await startApp({ viewport: { width: 1280, height: 860 } });
try {
  const { page, errors } = await openFresh(app);
  await page.evaluate(({ labels, seeds }) => {
    const a = window.__multiact.app;
    let t = { version: 1, modelId: a.manifest.id, segments: [] };
    labels.forEach((l, i) => {
      const d = a.manifest.defaultLengths[l];
      t.segments.push({ id: `s${i + 1}`, label: l, style: a.manifest.styles.includes('normal') ? 'normal' : a.manifest.styles[0] ?? '', duration: Math.min(d.action, 116 - d.transition), seed: seeds[i] });
    });
    a.edit({ kind: 'replace', timeline: t });
  }, walk);
  await waitGenerated(page, STEPS, 900_000);
  await page.addStyleTag({ content: '#now, .model-bar { visibility: hidden !important; }' });
  // full quality, as a GPU draws it (with software WebGL the viewer waits to be asked)
  await page.evaluate(() => window.__multiact.viewer.enhance());
  await page.waitForFunction(() => window.__multiact.viewer.isEnhanced, null, { timeout: 90_000 });
  const info = await page.evaluate(() => {
    const a = window.__multiact.app;
    const r = a.loop.results();
    let start = 0;
    const spans = r.map((x) => { const s = { start, action: start + x.transLen, end: start + x.transLen + x.currLen }; start = s.end; return s; });
    return { spans, reports: window.__multiact.finish().reports, labels: a.timeline.segments.map((s) => s.label) };
  });
  const raw = new Float32Array(await page.evaluate(() => window.__multiact.rawFrames()));
  const shown = new Float32Array(await page.evaluate(() => window.__multiact.frames()));
  const P = { raw: mod.jointPositions(bodyBytes, raw), fin: mod.jointPositions(bodyBytes, shown) };
  const T = raw.length / 315;
  console.log(`${STEPS} steps, ${T} frames: ${info.labels.join(', ')}`);
  const zup = (A, t, j) => [A[t * 156 + 3 * j], A[t * 156 + 3 * j + 1], A[t * 156 + 3 * j + 2]];
  const three = ([x, y, z]) => [x, z, -y]; // the viewer's scene root turns Z-up into three's Y-up

  const setMode = (asGenerated) => page.evaluate((g) => window.__multiact.setFinish({ seams: true, ground: true, feet: true, asGenerated: g }), asGenerated);
  /** Poses frame f, camera at target + offset (three coordinates), returns a PNG of the stage clip. */
  const shoot = async (f, target, offset, clip) => {
    await page.evaluate(([f, target, offset]) => {
      const v = window.__multiact.viewer;
      v.pause();
      v.follow = false;
      v.seek(f);
      v.rig.controls.target.set(...target);
      v.rig.camera.position.set(target[0] + offset[0], target[1] + offset[1], target[2] + offset[2]);
      v.rig.controls.update();
    }, [f, target, offset]);
    await frames(page, 4);
    const box = await page.locator('#stage').boundingBox();
    return page.screenshot({ clip: { x: box.x + (box.width - clip[0]) / 2, y: box.y + (box.height - clip[1]) / 2, width: clip[0], height: clip[1] } });
  };
  /** Composes PNGs in the page: rows of tiles, a tile may overlay several images at equal weight. */
  const compose = async (rows, tileW, tileH, title) => {
    const b64 = rows.map((r) => r.map((t) => ({ label: t.label, imgs: t.imgs.map((b) => b.toString('base64')) })));
    const data = await page.evaluate(async ({ rows, tileW, tileH, title }) => {
      const load = (s) => new Promise((res, rej) => { const i = new Image(); i.onload = () => res(i); i.onerror = rej; i.src = `data:image/png;base64,${s}`; });
      const head = 30, lab = 22;
      const c = document.createElement('canvas');
      c.width = tileW * Math.max(...rows.map((r) => r.length));
      c.height = head + rows.length * (tileH + lab);
      const g = c.getContext('2d');
      g.fillStyle = '#fff'; g.fillRect(0, 0, c.width, c.height);
      g.fillStyle = '#222'; g.font = '16px sans-serif'; g.fillText(title, 8, 20);
      for (let r = 0; r < rows.length; r++) {
        for (let k = 0; k < rows[r].length; k++) {
          const t = rows[r][k];
          const x = k * tileW, y = head + r * (tileH + lab);
          for (let i = 0; i < t.imgs.length; i++) {
            g.globalAlpha = 1 / (i + 1); // running mean: every image at equal weight
            g.drawImage(await load(t.imgs[i]), x, y + lab, tileW, tileH);
          }
          g.globalAlpha = 1;
          g.strokeStyle = '#ccc'; g.strokeRect(x + 0.5, y + lab + 0.5, tileW - 1, tileH - 1);
          g.fillStyle = '#333'; g.font = '13px sans-serif'; g.fillText(t.label, x + 6, y + 16);
        }
      }
      return c.toDataURL('image/png').split(',')[1];
    }, { rows: b64, tileW, tileH, title });
    return Buffer.from(data, 'base64');
  };
  const write = (name, buf) => { fs.writeFileSync(path.join(OUT, name), buf); console.log('wrote', path.relative(ROOT, path.join(OUT, name))); };

  // 1. the seam finishing changed most
  let k = 1;
  for (let i = 2; i < STEPS; i++) if (info.reports[i].seamCm > info.reports[k].seamCm) k = i;
  const s = info.spans[k].start;
  const seamTarget = three(zup(P.raw, s - 1, 0)).map((v, i) => (i === 1 ? v + 0.15 : v));
  const front = [0.3, 0.1, 2.1]; // three coordinates: in front of the body (it faces world -Y = three +Z at rest)
  const seamRows = [];
  for (const g of [true, false]) {
    await setMode(g);
    const a = await shoot(s - 1, seamTarget, front, [420, 520]);
    const b = await shoot(s, seamTarget, front, [420, 520]);
    const tag = g ? 'as generated' : 'finished';
    seamRows.push([{ label: `${tag}: frame ${s - 1}`, imgs: [a] }, { label: `${tag}: frame ${s}`, imgs: [b] }, { label: `${tag}: both overlaid`, imgs: [a, b] }]);
  }
  write('finish-seam.png', await compose(seamRows, 420, 520, `Seam ${k}/${k + 1} (${info.labels[k - 1]} -> ${info.labels[k]}): finishing moved frame ${s} by up to ${info.reports[k].seamCm.toFixed(1)} cm`));

  // 2. a planted foot: a 9-frame window where the finished ankle stays and the generated one slides most
  // (a finished ankle within 3 cm of its lowest height in the step, the evaluation's contact rule, that
  // moves under 4 mm; failing that, under 1 cm: the figure's title says how far)
  const lowest = new Float64Array(2 * T);
  for (const sp of info.spans) {
    for (const [k, a] of [[0, 7], [1, 8]]) {
      let lo = Infinity;
      for (let t = sp.start; t < sp.end; t++) lo = Math.min(lo, zup(P.fin, t, a)[2]);
      for (let t = sp.start; t < sp.end; t++) lowest[2 * t + k] = lo;
    }
  }
  const planted = (t, a) => zup(P.fin, t, a)[2] < lowest[2 * t + (a - 7)] + 0.03;
  // one pass over the 9-frame windows: the best under 4 mm, the best under 1 cm, and the stillest
  let tight = null, loose = null, least = Infinity, low = 0;
  for (let t = info.spans[1].start; t + 8 < T; t++) {
    for (const a of [7, 8]) {
      if (!planted(t, a)) continue;
      const f0 = zup(P.fin, t, a), f1 = zup(P.fin, t + 8, a), r0 = zup(P.raw, t, a), r1 = zup(P.raw, t + 8, a);
      const still = Math.hypot(f1[0] - f0[0], f1[1] - f0[1]);
      const slide = Math.hypot(r1[0] - r0[0], r1[1] - r0[1]);
      low++;
      least = Math.min(least, still);
      if (still < 0.004 && (!tight || slide > tight.slide)) tight = { t, a, slide, still };
      if (still < 0.01 && (!loose || slide > loose.slide)) loose = { t, a, slide, still };
    }
  }
  const best = tight ?? loose;
  if (!best) {
    const med = (j) => { const z = []; for (let t = 0; t < T; t++) z.push(zup(P.fin, t, j)[2]); z.sort((x, y) => x - y); return (100 * z[z.length >> 1]).toFixed(1); };
    console.log(`finishShots: median finished height (cm) of the ankles ${med(7)} / ${med(8)}, the balls of the feet ${med(10)} / ${med(11)}`);
    console.log(`finishShots: no planted foot found (finished ankle still within 1 cm over 0.4 s; ${low} low ankle windows, the stillest moved ${(100 * least).toFixed(1)} cm); finish-foot.png not written`);
  }
  if (best) {
    const ankle = three(zup(P.fin, best.t, best.a));
    const target = [ankle[0], 0.08, ankle[2]];
    const side = [1.0, 0.06, 0.35];
    const footRows = [];
    for (const g of [true, false]) {
      await setMode(g);
      const imgs = [];
      for (const d of [0, 4, 8]) imgs.push(await shoot(best.t + d, target, side, [640, 320]));
      const tag = g ? 'as generated' : 'finished';
      footRows.push([{ label: `${tag}: frames ${best.t}, ${best.t + 4}, ${best.t + 8} overlaid`, imgs }]);
    }
    const step = info.spans.findIndex((x) => x.start <= best.t && best.t < x.end);
    write('finish-foot.png', await compose(footRows, 640, 320, `Planted ${best.a === 7 ? 'left' : 'right'} foot in step ${step + 1} (${info.labels[step]}): generated ankle slides ${(100 * best.slide).toFixed(1)} cm in 0.4 s, finished ${(1000 * best.still).toFixed(0)} mm`));
  }

  // 3. a foot step: the step whose feet finishing made step most (a pin out of the leg's reach), six
  // frames around the first lift, as generated (the foot slides) and finished (it lifts and steps)
  let ks = 0;
  for (let i = 1; i < STEPS; i++) if (info.reports[i].footSteps > info.reports[ks].footSteps) ks = i;
  let lift = null;
  for (let t = info.spans[ks].start; t < info.spans[ks].end && !lift; t++) {
    for (const a of [7, 8]) if (zup(P.fin, t, a)[2] - zup(P.raw, t, a)[2] > 0.025) { lift = { t, a }; break; }
  }
  if (info.reports[ks].footSteps > 0 && lift) {
    const t0 = Math.max(0, lift.t - 4);
    const ankle = three(zup(P.fin, lift.t, lift.a));
    const stepRows = [];
    for (const g of [true, false]) {
      await setMode(g);
      const row = [];
      for (let d = 0; d < 12; d += 2) row.push({ label: `${g ? 'generated' : 'finished'} ${t0 + d}`, imgs: [await shoot(t0 + d, [ankle[0], 0.3, ankle[2]], [2.2, 0.05, 0.8], [200, 300])] });
      stepRows.push(row);
    }
    write('finish-step.png', await compose(stepRows, 200, 300, `Step ${ks + 1} (${info.labels[ks]}): ${info.reports[ks].footSteps} foot steps where a planted foot left the leg's reach; frames ${t0}-${t0 + 10}`));
  }

  // 4. filmstrips: mid-action frame of every step, camera low at the side, on the pelvis
  for (const g of [false, true]) {
    await setMode(g);
    const rows = [];
    for (let r = 0; r < 4; r++) {
      const row = [];
      for (let c = 0; c < 5; c++) {
        const i = r * 5 + c;
        const sp = info.spans[i];
        const f = Math.floor((sp.action + sp.end) / 2);
        const pel = three(zup(g ? P.raw : P.fin, f, 0));
        const img = await shoot(f, [pel[0], 0.8, pel[2]], [3.3, -0.45, 1.3], [240, 440]);
        const lowest = Math.min(...[7, 8, 10, 11].map((j) => zup(g ? P.raw : P.fin, f, j)[2]));
        row.push({ label: `${i + 1} ${info.labels[i]} (${(100 * lowest).toFixed(1)} cm)`, imgs: [img] });
      }
      rows.push(row);
    }
    write(g ? 'finish-filmstrip-raw.png' : 'finish-filmstrip.png', await compose(rows, 240, 440,
      `20 steps ${g ? 'as generated' : 'finished (seams, ground, feet)'}; mid-action frame of each step, lowest foot joint height in brackets (real test mean 0.7 cm)`));
  }
  await setMode(false);
  if (errors.length) throw new Error(`finishShots: page errors: ${errors.join('; ')}`);
} finally {
  await app.close();
}
