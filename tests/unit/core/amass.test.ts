import { describe, expect, it } from 'vitest';
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { resampleMotion } from '../../../src/core/resample';
import { parseAmassNpz, writeAmassNpz } from '../../../src/core/amass';
import { FRAME_DIM, axisAngleToFrame } from '../../../src/core/frame';
import { parseNpz, writeNpz } from '../../../src/core/npy';
import { axisAngleToMatrix, rot6dToMatrix } from '../../../src/core/rotations';
import { prng } from './tinyBody';

function randomPoses(N: number, D: number, seed: number): Float64Array {
  const r = prng(seed);
  return new Float64Array(N * D).map(() => (r() - 0.5) * 2);
}

describe('AMASS npz', () => {
  it('parses poses (N,156), trans and mocap_framerate into 6D frames', () => {
    const N = 4, poses = randomPoses(N, 156, 1), trans = randomPoses(N, 3, 2);
    const bytes = writeNpz({
      poses: { dtype: '<f8', shape: [N, 156], data: poses },
      trans: { dtype: '<f8', shape: [N, 3], data: trans },
      mocap_framerate: { dtype: '<f8', shape: [], data: Float64Array.of(120) },
      gender: { dtype: '<f8', shape: [1], data: Float64Array.of(0) },
    }, true);
    const m = parseAmassNpz(bytes);
    expect(m.fps).toBe(120);
    expect(m.numFrames).toBe(N);
    expect(m.frames.length).toBe(N * FRAME_DIM);
    const R = new Float64Array(9), S = new Float64Array(9);
    for (let t = 0; t < N; t++) {
      for (let k = 0; k < 52; k++) {
        rot6dToMatrix(m.frames, t * FRAME_DIM + 6 * k, R);
        axisAngleToMatrix(poses, t * 156 + 3 * k, S);
        for (let i = 0; i < 9; i++) expect(R[i]).toBeCloseTo(S[i], 6);
      }
      for (let c = 0; c < 3; c++) expect(m.frames[t * FRAME_DIM + 312 + c]).toBeCloseTo(trans[3 * t + c], 6);
    }
  });

  it('pads body-only poses (N,66) with identity hands and accepts mocap_frame_rate (float32 poses)', () => {
    const N = 3, poses = Float32Array.from(randomPoses(N, 66, 3));
    const m = parseAmassNpz(writeNpz({
      poses: { dtype: '<f4', shape: [N, 66], data: poses },
      trans: { dtype: '<f4', shape: [N, 3], data: new Float32Array(9) },
      mocap_frame_rate: { dtype: '<f4', shape: [], data: Float32Array.of(30) },
    }));
    expect(m.fps).toBe(30);
    for (let t = 0; t < N; t++) {
      for (let k = 22; k < 52; k++) expect([...m.frames.subarray(t * FRAME_DIM + 6 * k, t * FRAME_DIM + 6 * k + 6)]).toEqual([1, 0, 0, 0, 1, 0]);
    }
  });

  it('write then parse is the identity on frames (round trip)', () => {
    const N = 5, poses = randomPoses(N, 156, 4), trans = randomPoses(N, 3, 5);
    const frames = new Float32Array(N * FRAME_DIM);
    for (let t = 0; t < N; t++) axisAngleToFrame(poses, 156 * t, trans, 3 * t, frames, t * FRAME_DIM);
    for (const compress of [true, false]) {
      const bytes = writeAmassNpz({ fps: 20, numFrames: N, frames }, { compress });
      const raw = parseNpz(bytes);
      expect(raw.get('poses')!.shape).toEqual([N, 156]);
      for (let i = 0; i < poses.length; i++) expect(raw.get('poses')!.data[i]).toBeCloseTo(poses[i], 5);
      const back = parseAmassNpz(bytes);
      expect(back.fps).toBe(20);
      for (let i = 0; i < frames.length; i++) expect(back.frames[i]).toBeCloseTo(frames[i], 5);
    }
  });

  it('reads the numpy-written walk fixture (gender <U7 skipped) and resamples it to 20 fps', () => {
    const m = parseAmassNpz(readFileSync(resolve(__dirname, '../../fixtures/amass_walk_30fps.npz')));
    expect(m.fps).toBe(30);
    expect(m.numFrames).toBe(45);
    const r = resampleMotion(m, 20);
    expect(r.numFrames).toBe(30);
    // frame 2 at 20 fps is source frame 3 at 30 fps
    for (let k = 0; k < 315; k++) expect(r.frames[2 * 315 + k]).toBeCloseTo(m.frames[3 * 315 + k], 5);
  });

  it('rejects missing keys and disagreeing shapes by name', () => {
    const ok = {
      poses: { dtype: '<f8', shape: [2, 156], data: new Float64Array(312) },
      trans: { dtype: '<f8', shape: [2, 3], data: new Float64Array(6) },
      mocap_framerate: { dtype: '<f8', shape: [], data: Float64Array.of(60) },
    };
    const { trans: _t, ...noTrans } = ok;
    expect(() => parseAmassNpz(writeNpz(noTrans))).toThrow(/amass\.parseAmassNpz: missing key "trans"/);
    const { mocap_framerate: _f, ...noRate } = ok;
    expect(() => parseAmassNpz(writeNpz(noRate))).toThrow(/missing key "mocap_framerate"/);
    expect(() => parseAmassNpz(writeNpz({ ...ok, trans: { dtype: '<f8', shape: [3, 3], data: new Float64Array(9) } })))
      .toThrow(/trans has shape \(3, 3\), expected \(2, 3\)/);
    expect(() => parseAmassNpz(writeNpz({ ...ok, poses: { dtype: '<f8', shape: [2, 63], data: new Float64Array(126) } })))
      .toThrow(/poses has shape \(2, 63\)/);
    expect(() => parseAmassNpz(writeNpz({ ...ok, mocap_framerate: { dtype: '<f8', shape: [], data: Float64Array.of(0) } })))
      .toThrow(/mocap_framerate 0 must be a positive number/);
    const nan = new Float64Array(312); nan[7] = NaN;
    expect(() => parseAmassNpz(writeNpz({ ...ok, poses: { dtype: '<f8', shape: [2, 156], data: nan } }))).toThrow(/flat index 7 is not finite/);
  });
});
