/**
 * Forward kinematics exactly as docs/contracts.md:
 *   G_0 = R0, p_0 = J_0 + x;
 *   G_j = G_P[j] R_j, p_j = p_P[j] + G_P[j] (J_j - J_P[j]).
 * Computed in float64 internally; no allocation per call.
 */
import { FRAME_DIM, TRANS_OFFSET } from './frame';
import { rot6dToMatrix, type Vec } from './rotations';

export interface Skeleton {
  /** Parent of each joint, -1 for the root; parents precede children. */
  parents: Int32Array;
  /** Rest joint positions in the body frame, 3 per joint. */
  restJoints: Float32Array;
}

let gRot = new Float64Array(52 * 9);
let gPos = new Float64Array(52 * 3);
const local = new Float64Array(9);

function ensureScratch(n: number): void {
  if (gRot.length < n * 9) {
    gRot = new Float64Array(n * 9);
    gPos = new Float64Array(n * 3);
  }
}

/** Throws unless the skeleton's arrays agree and parents precede children. */
export function validateSkeleton(skel: Skeleton, where = 'kinematics'): number {
  const n = skel.parents.length;
  if (n === 0) throw new Error(`${where}: skeleton has no joints`);
  if (skel.restJoints.length !== 3 * n) {
    throw new Error(`${where}: restJoints length ${skel.restJoints.length} != 3 * ${n} joints`);
  }
  if (skel.parents[0] !== -1) throw new Error(`${where}: root parent is ${skel.parents[0]}, expected -1`);
  for (let j = 1; j < n; j++) {
    const p = skel.parents[j];
    if (!(p >= 0 && p < j)) throw new Error(`${where}: parent of joint ${j} is ${p}; must be in [0, ${j})`);
  }
  return n;
}

/**
 * Forward kinematics of one 315-d frame at frame[frameOffset..].
 * outRot: world rotations (n*9, row-major), outPos: world joint positions (n*3).
 * The frame must carry n rotation slots (global + n-1 local); SMPL-H has n = 52.
 */
export function forwardKinematics(
  skel: Skeleton, frame: Vec, frameOffset: number, outRot: Vec, outPos: Vec,
): void {
  const parents = skel.parents, J = skel.restJoints;
  const n = parents.length;
  if (J.length !== 3 * n) {
    throw new Error(`kinematics.forwardKinematics: restJoints length ${J.length} != 3 * ${n} joints`);
  }
  if (6 * n + 3 > FRAME_DIM || frameOffset < 0 || frameOffset + FRAME_DIM > frame.length) {
    throw new Error(
      `kinematics.forwardKinematics: frame offset ${frameOffset} + ${FRAME_DIM} exceeds length ${frame.length}`,
    );
  }
  if (outRot.length < 9 * n || outPos.length < 3 * n) {
    throw new Error(`kinematics.forwardKinematics: outRot/outPos too small (${outRot.length}, ${outPos.length})`);
  }
  ensureScratch(n);
  const G = gRot, P = gPos;
  rot6dToMatrix(frame, frameOffset, G, 0);
  const t = frameOffset + TRANS_OFFSET;
  P[0] = J[0] + frame[t]; P[1] = J[1] + frame[t + 1]; P[2] = J[2] + frame[t + 2];
  if (parents[0] !== -1) throw new Error(`kinematics.forwardKinematics: root parent is ${parents[0]}, expected -1`);
  for (let j = 1; j < n; j++) {
    const p = parents[j];
    if (!(p >= 0 && p < j)) {
      throw new Error(`kinematics.forwardKinematics: parent of joint ${j} is ${p}; must be in [0, ${j})`);
    }
    rot6dToMatrix(frame, frameOffset + 6 * j, local, 0);
    const go = 9 * p, jo = 9 * j;
    for (let r = 0; r < 3; r++) {
      const a0 = G[go + 3 * r], a1 = G[go + 3 * r + 1], a2 = G[go + 3 * r + 2];
      G[jo + 3 * r] = a0 * local[0] + a1 * local[3] + a2 * local[6];
      G[jo + 3 * r + 1] = a0 * local[1] + a1 * local[4] + a2 * local[7];
      G[jo + 3 * r + 2] = a0 * local[2] + a1 * local[5] + a2 * local[8];
    }
    const dx = J[3 * j] - J[3 * p], dy = J[3 * j + 1] - J[3 * p + 1], dz = J[3 * j + 2] - J[3 * p + 2];
    P[3 * j] = P[3 * p] + G[go] * dx + G[go + 1] * dy + G[go + 2] * dz;
    P[3 * j + 1] = P[3 * p + 1] + G[go + 3] * dx + G[go + 4] * dy + G[go + 5] * dz;
    P[3 * j + 2] = P[3 * p + 2] + G[go + 6] * dx + G[go + 7] * dy + G[go + 8] * dz;
  }
  for (let i = 0; i < 9 * n; i++) outRot[i] = G[i];
  for (let i = 0; i < 3 * n; i++) outPos[i] = P[i];
}

/**
 * Joint positions for every frame of a motion (T*315) -> out (T*n*3). Allocates out if not given.
 */
export function motionJointPositions(skel: Skeleton, frames: Float32Array, out?: Float32Array): Float32Array {
  const n = skel.parents.length;
  if (frames.length % FRAME_DIM !== 0) {
    throw new Error(`kinematics.motionJointPositions: frames length ${frames.length} not a multiple of ${FRAME_DIM}`);
  }
  const T = frames.length / FRAME_DIM;
  const res = out ?? new Float32Array(T * n * 3);
  if (res.length < T * n * 3) throw new Error(`kinematics.motionJointPositions: out length ${res.length} < ${T * n * 3}`);
  const rot = new Float32Array(9 * n), pos = new Float32Array(3 * n);
  for (let t = 0; t < T; t++) {
    forwardKinematics(skel, frames, t * FRAME_DIM, rot, pos);
    res.set(pos, t * n * 3);
  }
  return res;
}
