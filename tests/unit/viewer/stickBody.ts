/**
 * A small 52-joint test body: plausible SMPL-H-like T-pose joints (body frame: Y up, faces +Z,
 * pelvis at the origin, the body's left at +X) and one box per bone, weighted to the bone's parent
 * joint at one end and split between parent and child at the other (so blending is exercised).
 */
import type { Body } from '../../../src/core/body';
import { JOINT_NAMES, PARENTS } from '../../../src/core/skeleton';

function leftJoints(): Map<number, [number, number, number]> {
  const m = new Map<number, [number, number, number]>();
  m.set(1, [0.06, -0.09, 0]); m.set(4, [0.1, -0.48, 0]); m.set(7, [0.09, -0.88, -0.04]); m.set(10, [0.11, -0.94, 0.08]);
  m.set(13, [0.08, 0.42, 0]); m.set(16, [0.18, 0.44, -0.01]); m.set(18, [0.44, 0.44, -0.03]); m.set(20, [0.7, 0.44, -0.03]);
  const fingers: [number, number][] = [[0.03, 0], [0.01, 0], [-0.03, 0], [-0.01, 0]]; // index, middle, pinky, ring (z)
  fingers.forEach(([z], f) => {
    for (let k = 0; k < 3; k++) m.set(22 + 3 * f + k, [0.79 + 0.03 * k, 0.44, -0.03 + z]);
  });
  for (let k = 0; k < 3; k++) m.set(34 + k, [0.73 + 0.025 * k, 0.43, 0.01 + 0.02 * k]);
  return m;
}

export function stickJoints(): Float32Array {
  const J = new Float32Array(52 * 3);
  const center: [number, [number, number, number]][] = [
    [0, [0, 0, 0]], [3, [0, 0.11, -0.02]], [6, [0, 0.25, 0]], [9, [0, 0.31, 0.02]], [12, [0, 0.52, -0.01]], [15, [0, 0.6, 0.04]],
  ];
  for (const [j, p] of center) J.set(p, 3 * j);
  for (const [j, p] of leftJoints()) {
    J.set(p, 3 * j);
    const r = j >= 22 ? j + 15 : j + 1; // right twin: hands +15, body joints alternate left/right
    J.set([-p[0], p[1], p[2]], 3 * r);
  }
  return J;
}

export function stickBody(): Body {
  const J = stickJoints();
  const positions: number[] = [], normals: number[] = [], faces: number[] = [], idx: number[] = [], wts: number[] = [];
  const addBox = (a: number[], b: number[], pa: number, pb: number, r: number) => {
    const base = positions.length / 3;
    for (let c = 0; c < 8; c++) {
      const end = c & 1 ? b : a;
      const dx = c & 2 ? r : -r, dz = c & 4 ? r : -r;
      positions.push(end[0] + dx, end[1], end[2] + dz);
      normals.push(Math.sign(dx) * 0.7071, 0, Math.sign(dz) * 0.7071);
      if (end === a) { idx.push(pa, 0, 0, 0); wts.push(1, 0, 0, 0); } else { idx.push(pa, pb, 0, 0); wts.push(0.5, 0.5, 0, 0); }
    }
    const quads = [[0, 2, 6, 4], [1, 5, 7, 3], [0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6]];
    for (const [p, q, s, t] of quads) faces.push(base + p, base + q, base + s, base + p, base + s, base + t);
  };
  for (let j = 1; j < 52; j++) {
    const p = PARENTS[j];
    addBox(Array.from(J.subarray(3 * p, 3 * p + 3)), Array.from(J.subarray(3 * j, 3 * j + 3)), p, j, j >= 22 ? 0.006 : 0.03);
  }
  // Head: a box from the head joint up to the crown.
  addBox([J[45], J[46], J[47]], [J[45], J[46] + 0.2, J[47]], 15, 15, 0.08);
  return {
    name: 'stick-test', jointNames: [...JOINT_NAMES], parents: Int32Array.from(PARENTS),
    restJoints: J, positions: Float32Array.from(positions), normals: Float32Array.from(normals),
    faces: Uint32Array.from(faces), skinIndices: Uint16Array.from(idx), skinWeights: Float32Array.from(wts),
    license: 'test', notice: 'test body built in code',
  };
}
