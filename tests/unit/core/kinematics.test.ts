import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import { forwardKinematics, motionJointPositions } from '../../../src/core/kinematics';
import { FRAME_DIM, TRANS_OFFSET, axisAngleToFrame, restFrame } from '../../../src/core/frame';
import { axisAngleToMatrix, matrixTo6d } from '../../../src/core/rotations';
import { PARENTS } from '../../../src/core/skeleton';
import { prng, randomRestJoints } from './tinyBody';

function randomFrame(rand: () => number, scale = 1.5): Float32Array {
  const poses = new Float64Array(156).map(() => (rand() - 0.5) * scale);
  const trans = [rand() - 0.5, rand() - 0.5, rand()];
  return axisAngleToFrame(poses, 0, trans, 0, new Float32Array(FRAME_DIM)) as Float32Array;
}

/** Independent reference: chain 4x4 homogeneous transforms T_j = T_parent [R_j | J_j - J_parent]. */
function referenceFK(J: Float32Array, frame: Float32Array): number[][] {
  const T: number[][] = [];
  const mat = (k: number) => {
    const a = frame.subarray(6 * k, 6 * k + 6);
    const n1 = Math.hypot(a[0], a[1], a[2]);
    const b1 = [a[0] / n1, a[1] / n1, a[2] / n1];
    const d = b1[0] * a[3] + b1[1] * a[4] + b1[2] * a[5];
    const u = [a[3] - d * b1[0], a[4] - d * b1[1], a[5] - d * b1[2]];
    const n2 = Math.hypot(u[0], u[1], u[2]);
    const b2 = u.map((x) => x / n2);
    const b3 = [b1[1] * b2[2] - b1[2] * b2[1], b1[2] * b2[0] - b1[0] * b2[2], b1[0] * b2[1] - b1[1] * b2[0]];
    return [...b1, ...b2, ...b3];
  };
  const x = frame.subarray(TRANS_OFFSET, TRANS_OFFSET + 3);
  for (let j = 0; j < 52; j++) {
    const R = mat(j);
    const p = PARENTS[j];
    const t = p < 0 ? [J[0] + x[0], J[1] + x[1], J[2] + x[2]] : [J[3 * j] - J[3 * p], J[3 * j + 1] - J[3 * p + 1], J[3 * j + 2] - J[3 * p + 2]];
    const L = [R[0], R[1], R[2], t[0], R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2], 0, 0, 0, 1];
    if (p < 0) { T.push(L); continue; }
    const P = T[p];
    const M = new Array(16).fill(0);
    for (let r = 0; r < 4; r++) for (let c = 0; c < 4; c++) for (let k = 0; k < 4; k++) M[4 * r + c] += P[4 * r + k] * L[4 * k + c];
    T.push(M);
  }
  return T;
}

describe('forwardKinematics', () => {
  it('matches an independent 4x4 chain on random poses', () => {
    const rand = prng(11);
    for (let trial = 0; trial < 20; trial++) {
      const J = randomRestJoints(rand, trial % 2 === 0);
      const frame = randomFrame(rand);
      const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
      forwardKinematics({ parents: Int32Array.from(PARENTS), restJoints: J }, frame, 0, rot, pos);
      const T = referenceFK(J, frame);
      for (let j = 0; j < 52; j++) {
        const M = T[j];
        for (let r = 0; r < 3; r++) {
          expect(pos[3 * j + r]).toBeCloseTo(M[4 * r + 3], 5);
          for (let c = 0; c < 3; c++) expect(rot[9 * j + 3 * r + c]).toBeCloseTo(M[4 * r + c], 5);
        }
      }
    }
  });

  it('rest pose gives the rest joints plus the translation (property)', () => {
    fc.assert(fc.property(fc.integer({ min: 1, max: 1e6 }), fc.boolean(), (seed, rootAtOrigin) => {
      const rand = prng(seed);
      const J = randomRestJoints(rand, rootAtOrigin);
      const x = [rand() - 0.5, rand() - 0.5, rand() - 0.5];
      const frame = restFrame(new Float32Array(FRAME_DIM), 0, x[0], x[1], x[2]) as Float32Array;
      const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
      forwardKinematics({ parents: Int32Array.from(PARENTS), restJoints: J }, frame, 0, rot, pos);
      for (let j = 0; j < 52; j++) {
        for (let c = 0; c < 3; c++) expect(Math.abs(pos[3 * j + c] - (J[3 * j + c] + Math.fround(x[c])))).toBeLessThan(1e-6);
        expect([...rot.subarray(9 * j, 9 * j + 9)]).toEqual([1, 0, 0, 0, 1, 0, 0, 0, 1]);
      }
    }), { numRuns: 100 });
  });

  it('root rotation turns the body about the rest pelvis joint (p_0 = J_0 + x)', () => {
    const rand = prng(5);
    const J = randomRestJoints(rand, false);
    const frame = restFrame(new Float32Array(FRAME_DIM)) as Float32Array;
    const R = axisAngleToMatrix([0.3, -1.1, 0.4], 0, new Float64Array(9));
    matrixTo6d(R, 0, frame, 0);
    const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
    forwardKinematics({ parents: Int32Array.from(PARENTS), restJoints: J }, frame, 0, rot, pos);
    for (let j = 0; j < 52; j++) {
      const d = [J[3 * j] - J[0], J[3 * j + 1] - J[1], J[3 * j + 2] - J[2]];
      for (let r = 0; r < 3; r++) {
        expect(pos[3 * j + r]).toBeCloseTo(J[r] + R[3 * r] * d[0] + R[3 * r + 1] * d[1] + R[3 * r + 2] * d[2], 5);
      }
    }
  });

  it('a joint rotation moves only its descendants', () => {
    const rand = prng(9);
    const J = randomRestJoints(rand);
    const frame = restFrame(new Float32Array(FRAME_DIM)) as Float32Array;
    matrixTo6d(axisAngleToMatrix([0, 0, 1.2], 0, new Float64Array(9)), 0, frame, 6 * 18); // left_elbow
    const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
    forwardKinematics({ parents: Int32Array.from(PARENTS), restJoints: J }, frame, 0, rot, pos);
    const isDesc = (j: number): boolean => j === 18 || (j > 0 && isDesc(PARENTS[j]));
    for (let j = 0; j < 52; j++) {
      const moved = Math.hypot(pos[3 * j] - J[3 * j], pos[3 * j + 1] - J[3 * j + 1], pos[3 * j + 2] - J[3 * j + 2]) > 1e-6;
      if (!isDesc(j) || j === 18) expect(moved).toBe(false);
    }
    expect(isDesc(20) && Math.hypot(pos[60] - J[60], pos[61] - J[61]) > 1e-4).toBe(true);
  });

  it('reads a frame at an offset and runs over a whole motion', () => {
    const rand = prng(3);
    const J = randomRestJoints(rand);
    const f0 = randomFrame(rand), f1 = randomFrame(rand);
    const motion = new Float32Array(2 * FRAME_DIM);
    motion.set(f0, 0); motion.set(f1, FRAME_DIM);
    const skel = { parents: Int32Array.from(PARENTS), restJoints: J };
    const all = motionJointPositions(skel, motion);
    const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
    forwardKinematics(skel, f1, 0, rot, pos);
    expect([...all.subarray(156, 312)]).toEqual([...pos]);
  });

  it('throws on bad input naming the module', () => {
    const skel = { parents: Int32Array.from(PARENTS), restJoints: new Float32Array(52 * 3) };
    const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
    expect(() => forwardKinematics(skel, new Float32Array(300), 0, rot, pos)).toThrow(/kinematics\.forwardKinematics: frame offset 0/);
    expect(() => forwardKinematics({ parents: skel.parents, restJoints: new Float32Array(9) }, new Float32Array(315), 0, rot, pos)).toThrow(/restJoints length 9/);
    const badParents = Int32Array.from(PARENTS); badParents[5] = 7;
    const frame = restFrame(new Float32Array(FRAME_DIM)) as Float32Array;
    expect(() => forwardKinematics({ parents: badParents, restJoints: skel.restJoints }, frame, 0, rot, pos)).toThrow(/parent of joint 5 is 7/);
  });
});
