/**
 * The 315-d motion frame (docs/contracts.md): [0:6] global orientation 6D, [6:312] joints 1..51
 * local rotation 6D (joint j at 6 + 6*(j-1)), [312:315] translation x.
 * Rotation slot k (0 = global, k = joint k otherwise) is at offset 6*k.
 */
import { NUM_JOINTS } from './skeleton';
import {
  axisAngleToMatrix, matrixTo6d, matrixToAxisAngle, rot6dToMatrix, type Vec,
} from './rotations';

export const FRAME_DIM = 315;
export const NUM_ROTATIONS = NUM_JOINTS; // global + 51 local
export const TRANS_OFFSET = 312;
/** AMASS axis-angle pose vector length: global 3 + body 63 + hands 90. */
export const POSE_AA_DIM = 156;

/** Offset of rotation slot k (0 = global orientation, 1..51 = joint k) inside a frame. */
export function rotationOffset(k: number): number {
  return 6 * k;
}

/** Writes the rest pose (all identity rotations) with translation (tx,ty,tz) at out[oo..oo+315). */
export function restFrame(out: Vec, oo = 0, tx = 0, ty = 0, tz = 0): Vec {
  for (let k = 0; k < NUM_ROTATIONS; k++) {
    const o = oo + 6 * k;
    out[o] = 1; out[o + 1] = 0; out[o + 2] = 0; out[o + 3] = 0; out[o + 4] = 1; out[o + 5] = 0;
  }
  out[oo + TRANS_OFFSET] = tx; out[oo + TRANS_OFFSET + 1] = ty; out[oo + TRANS_OFFSET + 2] = tz;
  return out;
}

/** Unpacks the 52 rotations of a frame into matrices: out[9k..9k+9) = slot k (Gram-Schmidt on the 6D). */
export function frameToMatrices(frame: Vec, fo: number, out: Vec, oo = 0): Vec {
  for (let k = 0; k < NUM_ROTATIONS; k++) rot6dToMatrix(frame, fo + 6 * k, out, oo + 9 * k);
  return out;
}

/** Packs 52 rotation matrices (9 each) and a translation into a frame at out[oo..oo+315). */
export function matricesToFrame(rots: Vec, ro: number, trans: Vec, to: number, out: Vec, oo = 0): Vec {
  for (let k = 0; k < NUM_ROTATIONS; k++) matrixTo6d(rots, ro + 9 * k, out, oo + 6 * k);
  out[oo + TRANS_OFFSET] = trans[to];
  out[oo + TRANS_OFFSET + 1] = trans[to + 1];
  out[oo + TRANS_OFFSET + 2] = trans[to + 2];
  return out;
}

const tmpM = new Float64Array(9);

/**
 * AMASS axis-angle pose (156 = global 3, then joints 1..51 three each) and translation -> frame.
 */
export function axisAngleToFrame(poses: Vec, po: number, trans: Vec, to: number, out: Vec, oo = 0): Vec {
  for (let k = 0; k < NUM_ROTATIONS; k++) {
    axisAngleToMatrix(poses, po + 3 * k, tmpM, 0);
    matrixTo6d(tmpM, 0, out, oo + 6 * k);
  }
  out[oo + TRANS_OFFSET] = trans[to];
  out[oo + TRANS_OFFSET + 1] = trans[to + 1];
  out[oo + TRANS_OFFSET + 2] = trans[to + 2];
  return out;
}

/** Frame -> AMASS axis-angle pose (156) at outPoses[po..] and translation (3) at outTrans[to..]. */
export function frameToAxisAngle(frame: Vec, fo: number, outPoses: Vec, po: number, outTrans: Vec, to: number): void {
  for (let k = 0; k < NUM_ROTATIONS; k++) {
    rot6dToMatrix(frame, fo + 6 * k, tmpM, 0);
    matrixToAxisAngle(tmpM, 0, outPoses, po + 3 * k);
  }
  outTrans[to] = frame[fo + TRANS_OFFSET];
  outTrans[to + 1] = frame[fo + TRANS_OFFSET + 1];
  outTrans[to + 2] = frame[fo + TRANS_OFFSET + 2];
}

/** Throws unless `frames` holds a whole number of frames; returns the count. */
export function frameCount(frames: { length: number }, where: string): number {
  if (frames.length % FRAME_DIM !== 0) {
    throw new Error(`${where}: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
  }
  return frames.length / FRAME_DIM;
}
