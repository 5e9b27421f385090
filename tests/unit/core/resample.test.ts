import { describe, expect, it } from 'vitest';
import { resampleMotion } from '../../../src/core/resample';
import { FRAME_DIM, axisAngleToFrame } from '../../../src/core/frame';
import { rot6dToAxisAngle } from '../../../src/core/rotations';
import type { Motion } from '../../../src/core/motion';

/** Every rotation turns about a fixed axis at constant speed; translation moves linearly. */
function uniformMotion(N: number, fps: number, omega: number): Motion {
  const frames = new Float32Array(N * FRAME_DIM);
  for (let t = 0; t < N; t++) {
    const poses = new Float64Array(156);
    for (let k = 0; k < 52; k++) poses.set([0, omega * t / fps, 0], 3 * k);
    poses.set([omega * t / fps, 0, 0], 3 * 18);
    axisAngleToFrame(poses, 0, [t / fps, 2 * t / fps, 0.9], 0, frames, t * FRAME_DIM);
  }
  return { fps, numFrames: N, frames };
}

describe('resampleMotion', () => {
  it('30 -> 20 fps: frame count and exact slerp/lerp of a uniform rotation', () => {
    const m = uniformMotion(31, 30, 1.2); // 1 s
    const r = resampleMotion(m, 20);
    expect(r.fps).toBe(20);
    expect(r.numFrames).toBe(21);
    const aa = new Float64Array(3);
    for (let i = 0; i < r.numFrames; i++) {
      const time = i / 20;
      rot6dToAxisAngle(r.frames, i * FRAME_DIM + 6 * 5, aa);
      expect(aa[1]).toBeCloseTo(1.2 * time, 5);
      rot6dToAxisAngle(r.frames, i * FRAME_DIM + 6 * 18, aa);
      expect(aa[0]).toBeCloseTo(1.2 * time, 5);
      expect(r.frames[i * FRAME_DIM + 312]).toBeCloseTo(time, 5);
      expect(r.frames[i * FRAME_DIM + 313]).toBeCloseTo(2 * time, 5);
    }
  });

  it('same fps is the identity; upsampling keeps original frames at shared times', () => {
    const m = uniformMotion(10, 20, 0.7);
    const same = resampleMotion(m, 20);
    for (let i = 0; i < m.frames.length; i++) expect(same.frames[i]).toBeCloseTo(m.frames[i], 6);
    const up = resampleMotion(m, 60);
    expect(up.numFrames).toBe(28);
    for (let t = 0; t < 10; t++) {
      for (let k = 0; k < FRAME_DIM; k++) expect(up.frames[3 * t * FRAME_DIM + k]).toBeCloseTo(m.frames[t * FRAME_DIM + k], 5);
    }
  });

  it('slerps along the shortest arc across the pi boundary', () => {
    const frames = new Float32Array(2 * FRAME_DIM);
    const p0 = new Float64Array(156), p1 = new Float64Array(156);
    p0.set([0, 0, Math.PI - 0.1], 0); p1.set([0, 0, -(Math.PI - 0.1)], 0); // 0.2 rad apart through pi
    axisAngleToFrame(p0, 0, [0, 0, 0], 0, frames, 0);
    axisAngleToFrame(p1, 0, [0, 0, 0], 0, frames, FRAME_DIM);
    const r = resampleMotion({ fps: 1, numFrames: 2, frames }, 2);
    const aa = rot6dToAxisAngle(r.frames, FRAME_DIM, new Float64Array(3));
    expect(Math.abs(Math.hypot(aa[0], aa[1], aa[2]) - Math.PI)).toBeLessThan(1e-5);
  });

  it('rejects bad fps and inconsistent motions', () => {
    const m = uniformMotion(3, 30, 1);
    expect(() => resampleMotion(m, 0)).toThrow(/resample\.resampleMotion: target fps 0/);
    expect(() => resampleMotion({ ...m, numFrames: 4 }, 20)).toThrow(/numFrames 4 disagrees/);
    expect(resampleMotion({ fps: 30, numFrames: 0, frames: new Float32Array(0) }, 20).numFrames).toBe(0);
  });
});
