import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import {
  FRAME_DIM, TRANS_OFFSET, axisAngleToFrame, frameCount, frameToAxisAngle, frameToMatrices,
  matricesToFrame, restFrame, rotationOffset,
} from '../../../src/core/frame';
import { axisAngleToMatrix } from '../../../src/core/rotations';

describe('frame', () => {
  it('layout: global 6D at 0, joint j at 6 + 6(j-1), translation at 312', () => {
    expect(FRAME_DIM).toBe(315);
    expect(TRANS_OFFSET).toBe(312);
    expect(rotationOffset(0)).toBe(0);
    expect(rotationOffset(1)).toBe(6);
    expect(rotationOffset(51)).toBe(306);
    const poses = new Float64Array(156);
    poses.set([0, 0, 0.5], 3 * 7); // left_ankle about z
    const f = axisAngleToFrame(poses, 0, [1, 2, 3], 0, new Float32Array(FRAME_DIM));
    const R = axisAngleToMatrix([0, 0, 0.5], 0, new Float64Array(9));
    for (let i = 0; i < 6; i++) expect(f[6 + 6 * 6 + i]).toBeCloseTo(R[i], 6);
    expect([...f.slice(312)]).toEqual([1, 2, 3]);
    expect([...f.slice(0, 6)]).toEqual([1, 0, 0, 0, 1, 0]);
  });

  it('axis-angle pose <-> frame and matrices <-> frame round trips (property)', () => {
    fc.assert(fc.property(fc.array(fc.double({ min: -1.5, max: 1.5, noNaN: true }), { minLength: 159, maxLength: 159 }), (v) => {
      const poses = Float64Array.from(v.slice(0, 156)), trans = v.slice(156);
      const f = axisAngleToFrame(poses, 0, trans, 0, new Float64Array(FRAME_DIM + 4), 4);
      const p2 = new Float64Array(156), t2 = new Float64Array(3);
      frameToAxisAngle(f, 4, p2, 0, t2, 0);
      for (let i = 0; i < 156; i++) expect(Math.abs(p2[i] - poses[i])).toBeLessThan(1e-9);
      expect([...t2]).toEqual(trans);
      const mats = frameToMatrices(f, 4, new Float64Array(52 * 9));
      const f2 = matricesToFrame(mats, 0, t2, 0, new Float64Array(FRAME_DIM));
      for (let i = 0; i < FRAME_DIM; i++) expect(Math.abs(f2[i] - f[4 + i])).toBeLessThan(1e-12);
    }), { numRuns: 100 });
  });

  it('rest frame and frame counting', () => {
    const f = restFrame(new Float32Array(FRAME_DIM), 0, 0, 0, 0.9);
    expect(f[312 + 2]).toBeCloseTo(0.9);
    expect(frameCount(new Float32Array(630), 'w')).toBe(2);
    expect(() => frameCount(new Float32Array(100), 'where')).toThrow(/where: frames length 100 is not a multiple of 315/);
  });
});
