import { describe, expect, it } from 'vitest';
import { Quaternion, Vector3 } from 'three';
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import { exportBvh } from '../../../src/core/exportBvh';
import { JOINT_NAMES, PARENTS } from '../../../src/core/skeleton';
import { forwardKinematics } from '../../../src/core/kinematics';
import { axisAngleToMatrix, matrixTo6d, matrixToQuat, rot6dToMatrix } from '../../../src/core/rotations';
import { Rng } from '../../../src/core/rng';

function randomMotion(T: number, seed: number): { frames: Float32Array; rest: Float32Array } {
  const rng = new Rng(seed);
  const rest = new Float32Array(52 * 3);
  for (let j = 1; j < 52; j++) {
    const p = PARENTS[j];
    for (let c = 0; c < 3; c++) rest[3 * j + c] = rest[3 * p + c] + (rng.nextOpen01() - 0.5) * 0.3;
  }
  rest[1] += 0.9;
  const frames = new Float32Array(T * 315);
  const aa = new Float64Array(3), M = new Float64Array(9);
  for (let t = 0; t < T; t++) {
    for (let k = 0; k < 52; k++) {
      for (let c = 0; c < 3; c++) aa[c] = (rng.nextOpen01() - 0.5) * (k === 0 ? 6 : 2);
      axisAngleToMatrix(aa, 0, M, 0);
      matrixTo6d(M, 0, frames, t * 315 + 6 * k);
    }
    frames[t * 315 + 312] = rng.nextOpen01() * 2; frames[t * 315 + 313] = rng.nextOpen01() * 2; frames[t * 315 + 314] = 0.9;
  }
  return { frames, rest };
}

describe('exportBvh', () => {
  it.each([['cm', 100], ['m', 1]] as const)('in %s: loads back in three.js BVHLoader with the same joint rotations and world joint positions (1e-4 m)', (units, k) => {
    const T = 6;
    const { frames, rest } = randomMotion(T, 3);
    const text = exportBvh({ jointNames: JOINT_NAMES, parents: PARENTS, restJoints: rest }, frames, 20, units);
    const { skeleton, clip } = new BVHLoader().parse(text);
    expect(skeleton.bones.length).toBe(52 + 13); // joints + end sites (head, 2 feet, 10 finger tips)
    expect(clip.duration).toBeCloseTo((T - 1) / 20, 6);
    const byName = new Map(skeleton.bones.map((b) => [b.name, b]));
    const tracks = new Map(clip.tracks.map((tr) => [tr.name, tr]));
    const rot = new Float64Array(52 * 9), pos = new Float64Array(52 * 3), M = new Float64Array(9), q = new Float64Array(4);
    const qa = new Quaternion(), v = new Vector3();
    for (let t = 0; t < T; t++) {
      for (let j = 0; j < 52; j++) {
        const bone = byName.get(JOINT_NAMES[j])!;
        const tr = tracks.get(`${JOINT_NAMES[j]}.quaternion`)!;
        bone.quaternion.fromArray(Array.from(tr.values.slice(4 * t, 4 * t + 4)));
        if (j > 0) {
          // Local joint rotation: the BVH quaternion is exactly our 6D rotation.
          rot6dToMatrix(frames, t * 315 + 6 * j, M, 0);
          matrixToQuat(M, 0, q, 0);
          qa.set(q[1], q[2], q[3], q[0]);
          expect(Math.abs(qa.dot(bone.quaternion))).toBeCloseTo(1, 5);
        }
      }
      const ptr = tracks.get(`${JOINT_NAMES[0]}.position`)!;
      byName.get(JOINT_NAMES[0])!.position.fromArray(Array.from(ptr.values.slice(3 * t, 3 * t + 3)));
      skeleton.bones[0].updateMatrixWorld(true);
      forwardKinematics({ parents: PARENTS, restJoints: rest }, frames, t * 315, rot, pos);
      for (let j = 0; j < 52; j++) {
        v.setFromMatrixPosition(byName.get(JOINT_NAMES[j])!.matrixWorld);
        // Z-up metres -> Y-up units: (x, y, z) -> k (x, z, -y)
        expect(Math.abs(v.x / k - pos[3 * j])).toBeLessThan(1e-4);
        expect(Math.abs(v.y / k - pos[3 * j + 2])).toBeLessThan(1e-4);
        expect(Math.abs(v.z / k + pos[3 * j + 1])).toBeLessThan(1e-4);
      }
    }
  });

  it('writes offsets in the units asked for (a 0.9 m pelvis height reads 90 in cm, 0.9 in m)', () => {
    const { frames, rest } = randomMotion(1, 4);
    const skel = { jointNames: JOINT_NAMES, parents: PARENTS, restJoints: rest };
    const rootY = (txt: string) => Number(txt.trim().split('\n').at(-1)!.split(' ')[1]);
    expect(rootY(exportBvh(skel, frames, 20, 'cm'))).toBeCloseTo(100 * (rest[2] + 0.9), 3);
    expect(rootY(exportBvh(skel, frames, 20, 'm'))).toBeCloseTo(rest[2] + 0.9, 5);
    expect(() => exportBvh(skel, frames, 20, 'mm' as never)).toThrow(/exportBvh: units "mm" must be "cm" or "m"/);
  });

  it('rejects inconsistent input with the value at fault', () => {
    expect(() => exportBvh({ jointNames: JOINT_NAMES, parents: PARENTS, restJoints: new Float32Array(3) }, new Float32Array(315), 20))
      .toThrow(/1 rest joints disagree/);
    expect(() => exportBvh({ jointNames: JOINT_NAMES, parents: PARENTS, restJoints: new Float32Array(156) }, new Float32Array(316), 20))
      .toThrow(/frames length 316/);
  });
});
