import { describe, expect, it } from 'vitest';
import { forwardKinematics } from '../../../src/core/kinematics';
import { FRAME_DIM, axisAngleToFrame, restFrame } from '../../../src/core/frame';
import { axisAngleToMatrix } from '../../../src/core/rotations';
import { poseFeatures, skinVertexSubset, skinVertices, skinningMatrices, skinningMatrices4x4 } from '../../../src/core/skinning';
import { prng, tinyBody } from './tinyBody';
import type { Body } from '../../../src/core/body';

function pose(body: Body, frame: Float32Array) {
  const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
  forwardKinematics(body, frame, 0, rot, pos);
  return { rot, pos };
}

/** Naive LBS from the contract, with local rotations taken straight from the axis-angle pose. */
function referenceSkin(body: Body, poses: Float64Array, rot: Float32Array, pos: Float32Array): number[] {
  const N = body.positions.length / 3;
  const out: number[] = [];
  const feats: number[] = [];
  for (let j = 1; j < 52; j++) {
    const R = axisAngleToMatrix(poses, 3 * j, new Float64Array(9));
    for (let k = 0; k < 9; k++) feats.push(R[k] - (k % 4 === 0 ? 1 : 0));
  }
  for (let v = 0; v < N; v++) {
    const p = [0, 1, 2].map((c) => {
      let s = body.positions[3 * v + c];
      if (body.posedirs) for (let k = 0; k < 459; k++) s += body.posedirs[(3 * v + c) * 459 + k] * feats[k];
      return s;
    });
    const acc = [0, 0, 0];
    for (let k = 0; k < 4; k++) {
      const j = body.skinIndices[4 * v + k], w = body.skinWeights[4 * v + k];
      const G = rot.subarray(9 * j, 9 * j + 9), J = body.restJoints.subarray(3 * j, 3 * j + 3);
      for (let r = 0; r < 3; r++) {
        acc[r] += w * (G[3 * r] * (p[0] - J[0]) + G[3 * r + 1] * (p[1] - J[1]) + G[3 * r + 2] * (p[2] - J[2]) + pos[3 * j + r]);
      }
    }
    out.push(...acc);
  }
  return out;
}

describe('skinning', () => {
  it('rest pose reproduces the rest mesh (translated)', () => {
    const body = tinyBody(21, 40);
    const { rot, pos } = pose(body, restFrame(new Float32Array(FRAME_DIM), 0, 0.5, -1, 2) as Float32Array);
    const out = skinVertices(body, rot, pos, new Float32Array(120));
    for (let v = 0; v < 40; v++) {
      expect(out[3 * v]).toBeCloseTo(body.positions[3 * v] + 0.5, 5);
      expect(out[3 * v + 1]).toBeCloseTo(body.positions[3 * v + 1] - 1, 5);
      expect(out[3 * v + 2]).toBeCloseTo(body.positions[3 * v + 2] + 2, 5);
    }
  });

  for (const withDirs of [false, true]) {
    it(`matches the naive contract formula on random poses${withDirs ? ' with posedirs' : ''}`, () => {
      const rand = prng(withDirs ? 2 : 1);
      const body = tinyBody(22, 25, withDirs);
      for (let t = 0; t < 5; t++) {
        // t = 0: only the left elbow bent (most pose features are zero and skipped)
        const poses = t === 0 ? new Float64Array(156) : new Float64Array(156).map(() => (rand() - 0.5) * 2);
        if (t === 0) poses.set([0.3, 1.1, -0.2], 3 * 18);
        const frame = axisAngleToFrame(poses, 0, [rand(), rand(), rand()], 0, new Float32Array(FRAME_DIM)) as Float32Array;
        const { rot, pos } = pose(body, frame);
        const out = skinVertices(body, rot, pos, new Float32Array(75));
        const ref = referenceSkin(body, poses, rot, pos);
        for (let i = 0; i < 75; i++) expect(out[i]).toBeCloseTo(ref[i], 4);
        const ids = [24, 0, 7, 7];
        const sub = skinVertexSubset(body, rot, pos, ids, new Float32Array(12));
        ids.forEach((v, i) => { for (let c = 0; c < 3; c++) expect(sub[3 * i + c]).toBe(out[3 * v + c]); });
      }
    });
  }

  it('pose features are zero at rest and equal R_j - I of the local rotations', () => {
    const body = tinyBody(23);
    const rest = pose(body, restFrame(new Float32Array(FRAME_DIM)) as Float32Array);
    expect(poseFeatures(body.parents, rest.rot, new Float64Array(459)).every((x) => Math.abs(x) < 1e-7)).toBe(true);
    const poses = new Float64Array(156);
    poses.set([0.2, 0.5, -0.3], 3 * 18);
    poses.set([1, 0, 0], 0);
    const p = pose(body, axisAngleToFrame(poses, 0, [0, 0, 0], 0, new Float32Array(FRAME_DIM)) as Float32Array);
    const f = poseFeatures(body.parents, p.rot, new Float64Array(459));
    const R = axisAngleToMatrix(poses, 3 * 18, new Float64Array(9));
    for (let k = 0; k < 9; k++) expect(f[9 * 17 + k]).toBeCloseTo(R[k] - (k % 4 === 0 ? 1 : 0), 6);
    for (let k = 0; k < 9 * 17; k++) expect(Math.abs(f[k])).toBeLessThan(1e-6);
  });

  it('3x4 and 4x4 skinning matrices agree', () => {
    const body = tinyBody(24);
    const rand = prng(4);
    const frame = axisAngleToFrame(new Float64Array(156).map(() => rand() - 0.5), 0, [1, 2, 3], 0, new Float32Array(FRAME_DIM)) as Float32Array;
    const { rot, pos } = pose(body, frame);
    const a = skinningMatrices(body.restJoints, rot, pos, new Float64Array(52 * 12));
    const b = skinningMatrices4x4(body.restJoints, rot, pos, new Float32Array(52 * 16));
    for (let j = 0; j < 52; j++) {
      for (let r = 0; r < 3; r++) for (let c = 0; c < 4; c++) expect(b[16 * j + 4 * c + r]).toBeCloseTo(a[12 * j + 4 * r + c], 6);
      expect(b[16 * j + 15]).toBe(1);
    }
  });

  it('rejects bad vertex ids and short outputs', () => {
    const body = tinyBody(25);
    const { rot, pos } = pose(body, restFrame(new Float32Array(FRAME_DIM)) as Float32Array);
    expect(() => skinVertexSubset(body, rot, pos, [3, 20], new Float32Array(6))).toThrow(/skinning\.skinVertexSubset: ids\[1\] = 20/);
    expect(() => skinVertices(body, rot, pos, new Float32Array(10))).toThrow(/skinning\.skinVertices: out length 10/);
  });
});
