/** Helpers for the export e2e test: the dialog, downloads, a synthetic SMPL-H body, numpy FK. */
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { transformWithOxc } from 'vite';
import { ROOT } from './harness.mjs';

export const PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
  20, 22, 23, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50];

/** The page's npz writer (src/core/npy.ts) compiled for Node. */
export async function loadNpy() {
  const src = fs.readFileSync(path.join(ROOT, 'src/core/npy.ts'), 'utf8');
  const { code } = await transformWithOxc(src, 'npy.ts', { lang: 'ts' });
  const dir = path.join(ROOT, 'tests/e2e/out');
  fs.mkdirSync(dir, { recursive: true });
  const file = path.join(dir, `npy-export-${process.pid}.mjs`);
  fs.writeFileSync(file, code);
  process.once('exit', () => fs.rmSync(file, { force: true }));
  return import(pathToFileURL(file).href);
}

/** Opens the export dialog, sets the given radio choices, downloads; returns { name, bytes, shown }. */
export async function exportVia(page, choices) {
  await page.locator('.tb-export').click();
  await page.locator('.export-dialog[open]').waitFor({ timeout: 10_000 });
  for (const [k, v] of Object.entries(choices)) await page.locator(`.export-dialog input[name="${k}"][value="${v}"]`).check();
  const shown = (await page.locator('.export-name').textContent()).replace(/^File: /, '');
  const [dl] = await Promise.all([page.waitForEvent('download', { timeout: 60_000 }), page.locator('.export-go').click()]);
  await page.locator('.export-dialog[open]').waitFor({ state: 'detached', timeout: 10_000 }).catch(() => {});
  const p = await dl.path();
  return { name: dl.suggestedFilename(), bytes: fs.readFileSync(p), shown };
}

/** The JSON chunk of a GLB. */
export function glbJson(bytes) {
  const len = bytes.readUInt32LE(12);
  return JSON.parse(bytes.subarray(20, 20 + len).toString('utf8'));
}

/**
 * A synthetic SMPL-H model in the real npz layout on the given rest joints: per joint an
 * octahedron of 6 vertices weighted to it, J_regressor averaging them (so the joints are exact),
 * zero shapedirs, no posedirs. Made of proportions, nothing of the licensed model.
 */
export function smplhTestBody(npy, rest) {
  const J = 52, V = 6, N = J * V, F = J * 8;
  const v = new Float32Array(3 * N), f = new Int32Array(3 * F), w = new Float64Array(N * J), jr = new Float64Array(J * N);
  const dirs = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]];
  const tri = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
  for (let j = 0; j < J; j++) {
    const rad = j >= 22 ? 0.01 : 0.04;
    for (let k = 0; k < V; k++) {
      const i = j * V + k;
      for (let a = 0; a < 3; a++) v[3 * i + a] = rest[3 * j + a] + rad * dirs[k][a];
      w[i * J + j] = 1;
      jr[j * N + i] = 1 / V;
    }
    tri.forEach((t, q) => { for (let a = 0; a < 3; a++) f[3 * (j * 8 + q) + a] = j * V + t[a]; });
  }
  const kt = new Int32Array(2 * J);
  for (let j = 0; j < J; j++) { kt[j] = PARENTS[j]; kt[J + j] = j; }
  return Buffer.from(npy.writeNpz({
    v_template: { dtype: '<f4', shape: [N, 3], data: v },
    f: { dtype: '<i4', shape: [F, 3], data: f },
    weights: { dtype: '<f8', shape: [N, J], data: w },
    J_regressor: { dtype: '<f8', shape: [J, N], data: jr },
    kintree_table: { dtype: '<i4', shape: [2, J], data: kt },
    shapedirs: { dtype: '<f4', shape: [N, 3, 16], data: new Float32Array(N * 48) },
  }));
}

/** numpy's reading of an AMASS npz (tests/unit/core/amass_fk.py): keys, shapes, FK on `rest`. */
export function numpyFk(npzBytes, rest) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'e2e-amass-'));
  try {
    fs.writeFileSync(path.join(dir, 'm.npz'), npzBytes);
    const r3 = Array.from({ length: 52 }, (_, j) => [rest[3 * j], rest[3 * j + 1], rest[3 * j + 2]]);
    fs.writeFileSync(path.join(dir, 'rest.json'), JSON.stringify({ rest: r3, parents: PARENTS }));
    execFileSync('python3', [path.join(ROOT, 'tests/unit/core/amass_fk.py'), path.join(dir, 'm.npz'), path.join(dir, 'rest.json'), path.join(dir, 'out.json')]);
    return JSON.parse(fs.readFileSync(path.join(dir, 'out.json'), 'utf8'));
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}

/** numpy: the largest difference between two npz files' arrays of the given keys. */
export function npzMaxDiff(a, b, keys) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'e2e-npz-'));
  try {
    fs.writeFileSync(path.join(dir, 'a.npz'), a);
    fs.writeFileSync(path.join(dir, 'b.npz'), b);
    const code = `import numpy as np, sys\na = np.load(sys.argv[1]); b = np.load(sys.argv[2])\nprint(max(float(np.abs(a[k] - b[k]).max()) for k in sys.argv[3].split(',')))`;
    return Number(execFileSync('python3', ['-c', code, path.join(dir, 'a.npz'), path.join(dir, 'b.npz'), keys.join(',')]).toString());
  } finally {
    fs.rmSync(dir, { recursive: true, force: true });
  }
}
