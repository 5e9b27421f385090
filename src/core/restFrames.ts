/**
 * Rest-frame mapping between two 52-joint skeletons (docs/contracts.md, "Rest-frame mapping").
 *
 * Each skeleton gets, per joint j, a rest frame K_j (a rotation, body frame) built from its rest
 * geometry: K_j = F(d_j, s_j), the orthonormal frame whose y axis is the primary direction d_j and
 * whose x axis is the secondary s_j made orthogonal to it (the construction of
 * export/data/retarget.py). A pose with world rotations G_j puts joint j's anatomical frame at
 * G_j K_j; the same anatomical frames on another skeleton give G'_j = G_j K_j K'_j^T, so
 *   R'_0 = R_0 C_0,  R'_j = C_P[j]^T R_j C_j,  C_j = K_j K'_j^T.
 * Two kinds of rest frames:
 * - 'rig': our retargeted rig (the bundled models' motion). Every frame is the retarget's own:
 *   pelvis F(hip line, pelvis -> spine1), spine1 F(spine1 -> spine2, hip + shoulder lines),
 *   spine2/spine3 F(to the next spine joint / neck, shoulder line), neck F(neck -> head, +x). The
 *   retarget drove these bones onto the source's straight spine, so a standing frame has the root
 *   tilted forward by our rest spine1's offset (about 25 degrees) and spine1 bent back to match.
 * - 'smplh': SMPL-H (AMASS poses). Its rest is an upright T-pose with identity rotations, so the
 *   torso chain (pelvis, spine1-3, neck) takes the upright body axes: F(+x, +y) for the pelvis,
 *   F(+y, +x) above it, whatever the joints' zig-zag offsets.
 * Both kinds share the limbs: hips, knees, ankles F(bone, +x); collars F(bone, +y); shoulders and
 * elbows F(bone, -y left / +y right); finger segments 1-2 F(bone, +y). A leaf without its own bone
 * (head, wrists, feet, finger tips) keeps its parent's frame, so its local rotation is carried over.
 * Translation: pelvis world positions scale by s = leg length ratio (hip -> knee -> ankle) about
 * the world origin, so feet on z = 0 stay on it; x' = s (J_0 + x) - J'_0.
 */
import { pelvisOverSoles } from './body';
import { FRAME_DIM, NUM_ROTATIONS, TRANS_OFFSET } from './frame';
import { matMul, matMulTransA, matrixTo6d, rot6dToMatrix, type Vec } from './rotations';
import { JOINT_NAMES, NUM_JOINTS, PARENTS } from './skeleton';

export type RestFrameKind = 'rig' | 'smplh';

export interface PoseMap {
  /** C_j, row-major 3x3 per joint (52 * 9). */
  offsets: Float64Array;
  /** Pelvis world position scale (target leg length / source leg length). */
  scale: number;
  sourcePelvis: [number, number, number];
  targetPelvis: [number, number, number];
  /**
   * World-z metres added to the mapped translation (absent: 0). withGroundLift sets it so that a body
   * standing on the floor under the source rig stands on it as the target body too: the scale follows
   * the legs, not the depth of the feet below the ankles, and a taller SMPL-H body sank 4-5 cm without it.
   */
  lift?: number;
}

const W = 'restFrames';
const IX = new Map(JOINT_NAMES.map((n, i) => [n, i]));
const ix = (n: string): number => IX.get(n)!;
const TORSO = ['pelvis', 'spine1', 'spine2', 'spine3', 'neck'];

function sub(r: ArrayLike<number>, a: number, b: number): number[] {
  return [r[3 * a] - r[3 * b], r[3 * a + 1] - r[3 * b + 1], r[3 * a + 2] - r[3 * b + 2]];
}

function unit(v: number[], what: string): number[] {
  const n = Math.hypot(v[0], v[1], v[2]);
  if (!(n > 1e-9)) throw new Error(`${W}: degenerate rest direction for ${what} (length ${n})`);
  return [v[0] / n, v[1] / n, v[2] / n];
}

/** F(d, s) as row-major 3x3 into out[o..]: columns x = s orthogonalised, y = d, z = x cross y. */
function frameFrom(d: number[], s: number[], what: string, out: Float64Array, o: number): void {
  const y = unit(d, what);
  const k = s[0] * y[0] + s[1] * y[1] + s[2] * y[2];
  const x = unit([s[0] - k * y[0], s[1] - k * y[1], s[2] - k * y[2]], `${what} (secondary)`);
  const z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
  for (let r = 0; r < 3; r++) { out[o + 3 * r] = x[r]; out[o + 3 * r + 1] = y[r]; out[o + 3 * r + 2] = z[r]; }
}

/** The joint whose direction is joint j's primary axis, or -1 for a leaf that keeps its parent's frame. */
function primaryChild(j: number): number {
  const n = JOINT_NAMES[j];
  if (n === 'spine3') return ix('neck');
  if (/wrist$|_foot$|^head$|[a-z]3$/.test(n)) return -1;
  for (let c = j + 1; c < NUM_JOINTS; c++) if (PARENTS[c] === j) return c;
  return -1;
}

function secondary(n: string): number[] {
  if (/collar$/.test(n)) return [0, 1, 0];
  if (/(shoulder|elbow)$/.test(n)) return n.startsWith('left') ? [0, -1, 0] : [0, 1, 0];
  if (/(hip|knee|ankle)$/.test(n)) return [1, 0, 0];
  return [0, 1, 0]; // finger segments: palm up
}

/** Rest frames K_j (52 * 9) of a skeleton with rest joints `rest` (52 * 3, body frame). */
export function restFrames(rest: ArrayLike<number>, kind: RestFrameKind): Float64Array {
  if (rest.length !== 3 * NUM_JOINTS) throw new Error(`${W}: rest joints length ${rest.length}, expected ${3 * NUM_JOINTS}`);
  for (let i = 0; i < rest.length; i++) if (!Number.isFinite(rest[i])) throw new Error(`${W}: rest joint value ${rest[i]} at ${i} is not finite`);
  const K = new Float64Array(9 * NUM_JOINTS);
  const hip = sub(rest, ix('left_hip'), ix('right_hip'));
  const sh = sub(rest, ix('left_shoulder'), ix('right_shoulder'));
  for (let j = 0; j < NUM_JOINTS; j++) {
    const n = JOINT_NAMES[j];
    if (TORSO.includes(n)) {
      if (kind === 'smplh') {
        if (j === 0) frameFrom([1, 0, 0], [0, 1, 0], n, K, 0); else frameFrom([0, 1, 0], [1, 0, 0], n, K, 9 * j);
      } else if (j === 0) frameFrom(hip, sub(rest, ix('spine1'), 0), n, K, 0);
      else if (n === 'spine1') {
        const a = unit(hip, 'hip line'), b = unit(sh, 'shoulder line');
        frameFrom(sub(rest, ix('spine2'), j), [a[0] + b[0], a[1] + b[1], a[2] + b[2]], n, K, 9 * j);
      } else if (n === 'neck') frameFrom(sub(rest, ix('head'), j), [1, 0, 0], n, K, 9 * j);
      else frameFrom(sub(rest, primaryChild(j), j), sh, n, K, 9 * j);
      continue;
    }
    const c = primaryChild(j);
    if (c < 0) { K.copyWithin(9 * j, 9 * PARENTS[j], 9 * PARENTS[j] + 9); continue; }
    frameFrom(sub(rest, c, j), secondary(n), n, K, 9 * j);
  }
  return K;
}

/** Leg length (left hip -> knee -> ankle), metres. */
export function legLength(rest: ArrayLike<number>): number {
  const a = sub(rest, ix('left_knee'), ix('left_hip')), b = sub(rest, ix('left_ankle'), ix('left_knee'));
  return Math.hypot(a[0], a[1], a[2]) + Math.hypot(b[0], b[1], b[2]);
}

/** The mapping that carries a motion made for skeleton `src` onto skeleton `dst`. */
export function poseMap(src: ArrayLike<number>, srcKind: RestFrameKind, dst: ArrayLike<number>, dstKind: RestFrameKind): PoseMap {
  const Ks = restFrames(src, srcKind), Kd = restFrames(dst, dstKind);
  const offsets = new Float64Array(9 * NUM_JOINTS);
  const KdT = new Float64Array(9);
  for (let j = 0; j < NUM_JOINTS; j++) {
    for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) KdT[3 * r + c] = Kd[9 * j + 3 * c + r];
    matMul(Ks, 9 * j, KdT, 0, offsets, 9 * j);
  }
  const scale = legLength(dst) / legLength(src);
  if (!(Number.isFinite(scale) && scale > 0)) throw new Error(`${W}: leg length ratio ${scale} is not a positive number`);
  return { offsets, scale, sourcePelvis: [src[0], src[1], src[2]], targetPelvis: [dst[0], dst[1], dst[2]] };
}

/** The inverse mapping (dst back to src). */
export function invertPoseMap(m: PoseMap): PoseMap {
  const offsets = new Float64Array(9 * NUM_JOINTS);
  for (let j = 0; j < NUM_JOINTS; j++) {
    for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) offsets[9 * j + 3 * r + c] = m.offsets[9 * j + 3 * c + r];
  }
  // x = (x' + J'_0 - lift) / s - J_0: the inverse lift is -lift / s
  return { offsets, scale: 1 / m.scale, sourcePelvis: m.targetPelvis, targetPelvis: m.sourcePelvis, lift: -(m.lift ?? 0) / m.scale };
}

/**
 * `m` with the lift that keeps soles on the floor across the two bodies: the target's pelvis-over-soles
 * height less the scaled source's (the motion is grounded on the source body's soles, then mapped).
 */
export function withGroundLift(
  m: PoseMap, source: { restJoints: ArrayLike<number>; positions: ArrayLike<number> }, target: { restJoints: ArrayLike<number>; positions: ArrayLike<number> },
): PoseMap {
  return { ...m, lift: pelvisOverSoles(target, `${W}.withGroundLift (target)`) - m.scale * pelvisOverSoles(source, `${W}.withGroundLift (source)`) };
}

/** Whether the mapping changes nothing (same skeleton and kind). */
export function isIdentityMap(m: PoseMap, tol = 1e-12): boolean {
  for (let j = 0; j < NUM_JOINTS; j++) {
    for (let k = 0; k < 9; k++) if (Math.abs(m.offsets[9 * j + k] - (k % 4 === 0 ? 1 : 0)) > tol) return false;
  }
  return Math.abs(m.scale - 1) <= tol && Math.abs(m.lift ?? 0) <= tol && m.sourcePelvis.every((v, i) => Math.abs(v - m.targetPelvis[i]) <= tol);
}

const mR = new Float64Array(9), mT = new Float64Array(9), mOut = new Float64Array(9);

/** Maps one frame (rotations in float64, written as 6D) from src[so..] to out[oo..]; out may be src. */
export function mapFrame(m: PoseMap, src: Vec, so: number, out: Vec, oo: number): void {
  const C = m.offsets;
  const tx = src[so + TRANS_OFFSET], ty = src[so + TRANS_OFFSET + 1], tz = src[so + TRANS_OFFSET + 2];
  // descending order: joint j reads only its own slot, so out may alias src
  for (let k = NUM_ROTATIONS - 1; k >= 0; k--) {
    rot6dToMatrix(src, so + 6 * k, mR, 0);
    matMul(mR, 0, C, 9 * k, mT, 0);
    if (k === 0) matrixTo6d(mT, 0, out, oo);
    else { matMulTransA(C, 9 * PARENTS[k], mT, 0, mOut, 0); matrixTo6d(mOut, 0, out, oo + 6 * k); }
  }
  const s = m.scale, a = m.sourcePelvis, b = m.targetPelvis;
  out[oo + TRANS_OFFSET] = s * (a[0] + tx) - b[0];
  out[oo + TRANS_OFFSET + 1] = s * (a[1] + ty) - b[1];
  out[oo + TRANS_OFFSET + 2] = s * (a[2] + tz) - b[2] + (m.lift ?? 0);
}

/** Maps every frame of `frames` (N * 315) into a new array. */
export function mapFrames(m: PoseMap, frames: Float32Array): Float32Array {
  if (frames.length % FRAME_DIM !== 0) throw new Error(`${W}.mapFrames: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
  const out = new Float32Array(frames.length);
  for (let o = 0; o < frames.length; o += FRAME_DIM) mapFrame(m, frames, o, out, o);
  return out;
}
