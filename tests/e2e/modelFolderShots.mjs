/**
 * Opens a model folder in the BUILT page as a user does with `?model=models/<name>/`, drags three of
 * its labels onto the timeline, waits for them to be generated and takes a screenshot.
 *
 *   node tests/e2e/modelFolderShots.mjs <folder> [name]     (e.g. a bundle of synthetic BABEL files:
 *        python -m export babel-synthetic / babel-corpus / train / bundle, docs/training.md)
 *
 * The folder is copied into the private build as models/<name>/ (default "babel"), never into public/.
 * Prints the model id, label count, frame count and whether the page asks for SMPL-H (body null);
 * the screenshot is tests/e2e/out/folder-<name>.png.
 */
import fs from 'node:fs';
import path from 'node:path';
import { buildOnce, startApp } from './harness.mjs';
import { dragChip, openFresh, waitGenerated } from './appHelpers.mjs';

const [folder, name = 'babel'] = process.argv.slice(2);
if (!folder || !fs.existsSync(path.join(folder, 'manifest.json'))) {
  console.error('usage: node tests/e2e/modelFolderShots.mjs <folder with manifest.json> [name]');
  process.exit(2);
}
const manifest = JSON.parse(fs.readFileSync(path.join(folder, 'manifest.json'), 'utf8'));
const { dir } = await buildOnce();
const dst = path.join(dir, 'models', name);
fs.mkdirSync(dst, { recursive: true });
for (const f of fs.readdirSync(folder)) fs.copyFileSync(path.join(folder, f), path.join(dst, f));
const app = await startApp({ viewport: { width: 1280, height: 820 } });
try {
  const { page, errors } = await openFresh(app, `?model=models/${name}/`);
  const id = await page.evaluate(() => window.__multiact.modelId());
  const labels = await page.$$eval('.palette-chip', (els) => els.map((e) => e.dataset.label));
  const prompt = await page.locator('.smplh-prompt').isVisible();
  const pick = [0, 1, 2].map((i) => labels[i % labels.length]);
  for (const l of pick) {
    await page.locator(`.palette-chip[data-label="${l}"]`).scrollIntoViewIfNeeded();
    await dragChip(page, l);
  }
  const ms = await waitGenerated(page, pick.length, 300_000);
  const n = await page.evaluate(() => window.__multiact.numFrames());
  const finite = (await page.evaluate(() => window.__multiact.frames())).every(Number.isFinite);
  await page.evaluate(() => { const v = window.__multiact.viewer; v.pause(); v.seek(Math.floor(window.__multiact.numFrames() / 2)); });
  await page.waitForTimeout(300);
  await app.screenshot(page, `folder-${name}`);
  console.log(JSON.stringify({
    id, manifest_id: manifest.id, labels: labels.length, manifest_labels: manifest.labels.length, picked: pick,
    frames: n, finite, generated_ms: ms, smplh_prompt_visible: prompt, body: manifest.body, errors,
    screenshot: `tests/e2e/out/folder-${name}.png`,
  }));
} finally {
  await app.close();
}
