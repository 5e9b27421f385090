/**
 * Parity with the Python side (export/, `python -m export fixtures`): every conversion,
 * canonicalization and FK/skinning of the shared vectors in tests/fixtures/ to 1e-5.
 * Missing fixtures fail the test (they are part of the repository).
 */
import { describe, expect, it } from 'vitest';
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import {
  axisAngleToMatrix, axisAngleToQuat, eulerZYXToMatrix, matrixTo6d, matrixToAxisAngle,
  matrixToEulerZYX, matrixToQuat, quatToAxisAngle, quatToMatrix, rot6dToMatrix,
} from '../../../src/core/rotations';
import { faceFrontCanonicalize, uncanonicalize, zeroCanonicalize } from '../../../src/core/canonicalize';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { forwardKinematics } from '../../../src/core/kinematics';
import { skinVertexSubset } from '../../../src/core/skinning';
import { FRAME_DIM } from '../../../src/core/frame';

const ROOT = resolve(__dirname, '../../..');
const TOL = 1e-5;

function load<T>(rel: string): T {
  const path = resolve(ROOT, rel);
  let text: string;
  try {
    text = readFileSync(path, 'utf8');
  } catch (e) {
    throw new Error(`parity: fixture ${rel} is missing (run \`python -m export fixtures\`): ${(e as Error).message}`);
  }
  return JSON.parse(text) as T;
}

function need<T>(obj: Record<string, unknown>, key: string, file: string): T {
  if (!(key in obj)) throw new Error(`parity: ${file} has no key "${key}" (keys: ${Object.keys(obj).join(', ')})`);
  return obj[key] as T;
}

/** Largest absolute difference; fails with the row and what was compared. */
function expectClose(what: string, got: ArrayLike<number>, want: ArrayLike<number>, tol = TOL): void {
  expect(got.length, `${what}: length`).toBe(want.length);
  let worst = 0, at = -1;
  for (let i = 0; i < want.length; i++) {
    const d = Math.abs(got[i] - want[i]);
    if (!(d <= worst)) { worst = d; at = i; }
  }
  expect(worst, `${what}: max |diff| ${worst} at ${at} (got ${got[at]}, want ${want[at]})`).toBeLessThanOrEqual(tol);
}

const flat = (rows: number[][]) => Float64Array.from(rows.flat());

describe('parity with Python fixtures', () => {
  describe('rotations.json', () => {
    const F = 'tests/fixtures/rotations.json';
    const d = load<Record<string, unknown>>(F);
    const n = need<number>(d, 'n', F);
    const aa = need<number[][]>(d, 'axis_angle', F);
    const mat = need<number[][]>(d, 'matrix', F);
    const quat = need<number[][]>(d, 'quat', F);
    const r6 = need<number[][]>(d, 'rot6d', F);
    const eul = need<number[][]>(d, 'euler_zyx', F);
    const raw = need<number[][]>(d, 'rot6d_raw', F);
    const rawM = need<number[][]>(d, 'rot6d_raw_matrix', F);
    const m = new Float64Array(9), q = new Float64Array(4), v = new Float64Array(3), s = new Float64Array(6);

    it('has n rows in every table', () => {
      expect(n).toBeGreaterThan(0);
      for (const t of [aa, mat, quat, r6, eul, raw, rawM]) expect(t.length).toBe(n);
    });

    it('axis-angle -> matrix, quaternion; quaternion -> matrix', () => {
      for (let i = 0; i < n; i++) {
        expectClose(`row ${i} axisAngleToMatrix`, axisAngleToMatrix(aa[i], 0, m), mat[i]);
        axisAngleToQuat(aa[i], 0, q);
        // at angle pi, w = 0 and q, -q are both canonical
        const sgn = Math.abs(q[0]) < 1e-6 && q[1] * quat[i][1] + q[2] * quat[i][2] + q[3] * quat[i][3] < 0 ? -1 : 1;
        expectClose(`row ${i} axisAngleToQuat`, Array.from(q, (x) => sgn * x), quat[i]);
        expectClose(`row ${i} quatToMatrix`, quatToMatrix(quat[i], 0, m), mat[i]);
      }
    });

    it('matrix -> quaternion, axis-angle, 6D, ZYX Euler', () => {
      for (let i = 0; i < n; i++) {
        matrixToQuat(mat[i], 0, q);
        const w0 = Math.abs(quat[i][0]) < 1e-6;
        const sgn = w0 && q[1] * quat[i][1] + q[2] * quat[i][2] + q[3] * quat[i][3] < 0 ? -1 : 1;
        expectClose(`row ${i} matrixToQuat`, Array.from(q, (x) => sgn * x), quat[i]);
        matrixToAxisAngle(mat[i], 0, v);
        const angle = Math.hypot(aa[i][0], aa[i][1], aa[i][2]);
        // at angle pi, v and -v are the same rotation
        const flip = Math.abs(angle - Math.PI) < 1e-6 && v[0] * aa[i][0] + v[1] * aa[i][1] + v[2] * aa[i][2] < 0 ? -1 : 1;
        expectClose(`row ${i} matrixToAxisAngle`, Array.from(v, (x) => flip * x), aa[i]);
        expectClose(`row ${i} quatToAxisAngle`, Array.from(quatToAxisAngle(quat[i], 0, v), (x) => flip * x), aa[i]);
        expectClose(`row ${i} matrixTo6d`, matrixTo6d(mat[i], 0, s), r6[i]);
        expectClose(`row ${i} rot6dToMatrix`, rot6dToMatrix(r6[i], 0, m), mat[i]);
        expectClose(`row ${i} eulerZYXToMatrix`, eulerZYXToMatrix(eul[i], 0, m), mat[i]);
        matrixToEulerZYX(mat[i], 0, v);
        expectClose(`row ${i} matrixToEulerZYX -> matrix`, eulerZYXToMatrix(v, 0, m), mat[i]);
        const lock = Math.abs(Math.cos(eul[i][1])) < 1e-6; // gimbal lock: angles are not unique
        if (!lock) expectClose(`row ${i} matrixToEulerZYX`, v, eul[i]);
        else expect(Math.abs(v[1] - eul[i][1]), `row ${i} gimbal pitch`).toBeLessThan(TOL);
      }
    });

    it('Gram-Schmidt of unnormalised 6D', () => {
      for (let i = 0; i < n; i++) expectClose(`row ${i} rot6dToMatrix(raw)`, rot6dToMatrix(raw[i], 0, m), rawM[i]);
    });
  });

  describe('canonicalize.json', () => {
    const F = 'tests/fixtures/canonicalize.json';
    const d = load<Record<string, unknown>>(F);
    const frames = Float32Array.from(need<number[][]>(d, 'frames', F).flat());
    const anchor = need<number>(d, 'anchor', F);
    const ff = need<Record<string, unknown>>(d, 'face_front', F);
    const zero = need<Record<string, unknown>>(d, 'zero', F);

    for (const [name, fn, ref] of [
      ['face_front', faceFrontCanonicalize, ff], ['zero', zeroCanonicalize, zero],
    ] as const) {
      it(`${name}: C, frames and the inverse`, () => {
        const C = need<number[]>(ref, 'C', `${F} ${name}`);
        const want = flat(need<number[][]>(ref, 'frames', `${F} ${name}`));
        expect(frames.length % FRAME_DIM).toBe(0);
        const c = fn(frames, anchor);
        expectClose(`${name} C`, c.C, C.flat());
        expectClose(`${name} frames`, c.frames, want);
        expectClose(`${name} uncanonicalize`, uncanonicalize(Float32Array.from(want), C.flat(), c.origin), frames);
      });
    }
  });

  describe('fk_skin.json with public/models/body.bin', () => {
    const F = 'tests/fixtures/fk_skin.json';
    const d = load<Record<string, unknown>>(F);
    it('body.bin is the one the fixture was made from', () => {
      const bytes = readFileSync(resolve(ROOT, 'public/models/body.bin'));
      const sha = createHash('sha256').update(bytes).digest('hex');
      expect(sha, 'public/models/body.bin differs from the body the fixture was built with; regenerate fixtures').toBe(need<string>(d, 'body_sha256', F));
    });

    it('joints and skinned vertices of every frame', () => {
      const body = parseBodyAsset(readFileSync(resolve(ROOT, 'public/models/body.bin')));
      const frames = need<number[][]>(d, 'frames', F);
      const joints = need<number[][][]>(d, 'joints', F);
      const ids = need<number[]>(d, 'vertex_ids', F);
      const verts = need<number[][][]>(d, 'vertices', F);
      expect(frames.length).toBeGreaterThan(0);
      const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3), out = new Float32Array(3 * ids.length);
      frames.forEach((fr, k) => {
        forwardKinematics(body, Float32Array.from(fr), 0, rot, pos);
        expectClose(`frame ${k} joints`, pos, joints[k].flat());
        skinVertexSubset(body, rot, pos, ids, out);
        expectClose(`frame ${k} vertices`, out, verts[k].flat());
      });
    });
  });
});
