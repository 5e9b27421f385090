import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import { faceFrontCanonicalize, isRotationMatrix, uncanonicalize, zeroCanonicalize } from '../../../src/core/canonicalize';
import { FRAME_DIM, axisAngleToFrame } from '../../../src/core/frame';
import { eulerZYXToMatrix, matrixTo6d, matrixToEulerZYX, rot6dToMatrix } from '../../../src/core/rotations';
import { prng } from './tinyBody';

function randomMotion(seed: number, T: number): Float32Array {
  const r = prng(seed);
  const frames = new Float32Array(T * FRAME_DIM);
  for (let t = 0; t < T; t++) {
    const poses = new Float64Array(156).map(() => (r() - 0.5) * 1.5);
    axisAngleToFrame(poses, 0, [(r() - 0.5) * 4, (r() - 0.5) * 4, r()], 0, frames, t * FRAME_DIM);
    // global orientation from ZYX angles away from gimbal lock, so yaw/pitch/roll are well defined
    const e = [(r() - 0.5) * 2 * Math.PI, (r() - 0.5) * 2.8, (r() - 0.5) * 2 * Math.PI];
    matrixTo6d(eulerZYXToMatrix(e, 0, new Float64Array(9)), 0, frames, t * FRAME_DIM);
  }
  return frames;
}
const euler = (f: Float32Array, t: number) => matrixToEulerZYX(rot6dToMatrix(f, t * FRAME_DIM, new Float64Array(9)), 0, new Float64Array(3));
const arb = fc.record({ seed: fc.integer({ min: 1, max: 1e6 }), T: fc.integer({ min: 1, max: 6 }), a: fc.nat() });

describe('canonicalize', () => {
  it('face-front anchor has zero yaw and keeps pitch and roll; anchor translation becomes 0 (property)', () => {
    fc.assert(fc.property(arb, ({ seed, T, a }) => {
      const frames = randomMotion(seed, T);
      const anchor = a % T;
      const c = faceFrontCanonicalize(frames, anchor);
      const e0 = euler(frames, anchor), e1 = euler(c.frames, anchor);
      expect(Math.abs(e1[0])).toBeLessThan(1e-5);
      expect(e1[1]).toBeCloseTo(e0[1], 5);
      expect(e1[2]).toBeCloseTo(e0[2], 5);
      for (let k = 0; k < 3; k++) expect(Math.abs(c.frames[anchor * FRAME_DIM + 312 + k])).toBeLessThan(1e-6);
      expect(isRotationMatrix(c.C)).toBe(true);
      // C is a rotation about z only
      expect([c.C[2], c.C[5], c.C[6], c.C[7], c.C[8]].map((x) => +x.toFixed(6))).toEqual([0, 0, 0, 0, 1]);
      // joint rotations untouched
      for (let t = 0; t < T; t++) expect([...c.frames.subarray(t * FRAME_DIM + 6, t * FRAME_DIM + 312)]).toEqual([...frames.subarray(t * FRAME_DIM + 6, t * FRAME_DIM + 312)]);
    }), { numRuns: 200 });
  });

  it('zero canonicalization makes the anchor orientation the identity (property)', () => {
    fc.assert(fc.property(arb, ({ seed, T, a }) => {
      const frames = randomMotion(seed, T);
      const anchor = a % T;
      const c = zeroCanonicalize(frames, anchor);
      const R = rot6dToMatrix(c.frames, anchor * FRAME_DIM, new Float64Array(9));
      [1, 0, 0, 0, 1, 0, 0, 0, 1].forEach((v, i) => expect(Math.abs(R[i] - v)).toBeLessThan(1e-5));
    }), { numRuns: 200 });
  });

  it('canonicalize then uncanonicalize is the identity (both kinds, property)', () => {
    fc.assert(fc.property(arb, fc.boolean(), ({ seed, T, a }, zero) => {
      const frames = randomMotion(seed, T);
      const c = (zero ? zeroCanonicalize : faceFrontCanonicalize)(frames, a % T);
      const back = uncanonicalize(c.frames, c.C, c.origin);
      let worst = 0;
      for (let i = 0; i < frames.length; i++) worst = Math.max(worst, Math.abs(back[i] - frames[i]));
      expect(worst).toBeLessThan(2e-5);
    }), { numRuns: 200 });
  });

  it('relative geometry between frames is preserved (a rigid change of world frame)', () => {
    const frames = randomMotion(7, 4);
    const c = faceFrontCanonicalize(frames, 3);
    const d = (f: Float32Array, i: number, j: number) => Math.hypot(...[0, 1, 2].map((k) => f[i * FRAME_DIM + 312 + k] - f[j * FRAME_DIM + 312 + k]));
    expect(d(c.frames, 0, 2)).toBeCloseTo(d(frames, 0, 2), 5);
    // heights relative to the anchor are unchanged by a yaw-only C
    expect(c.frames[312 + 2]).toBeCloseTo(frames[312 + 2] - frames[3 * FRAME_DIM + 312 + 2], 5);
  });

  it('works in place and rejects bad anchors and shapes by name', () => {
    const frames = randomMotion(8, 3);
    const copy = frames.slice();
    const c = faceFrontCanonicalize(copy, 1, copy);
    expect(c.frames).toBe(copy);
    const ref = faceFrontCanonicalize(frames, 1);
    expect([...copy]).toEqual([...ref.frames]);
    expect(() => faceFrontCanonicalize(frames, 3)).toThrow(/canonicalize\.faceFrontCanonicalize: anchor 3 is not a frame index in \[0, 3\)/);
    expect(() => zeroCanonicalize(new Float32Array(100), 0)).toThrow(/canonicalize\.zeroCanonicalize: frames length 100/);
    expect(() => uncanonicalize(frames, [1, 0, 0], [0, 0, 0])).toThrow(/C has 3 entries/);
  });
});
