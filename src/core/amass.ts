/**
 * AMASS motion npz (docs/contracts.md). Read: poses (N,156) axis-angle (or (N,>=66), missing hand
 * joints padded with zero rotations), trans (N,3), mocap_framerate (or mocap_frame_rate) scalar.
 * Written: the full AMASS SMPL-H layout (writeAmassNpz). Both sides hold SMPL-H rest-frame poses;
 * the mapping to and from our rig is core/restFrames (applied by core/motionExport and the import).
 */
import { FRAME_DIM, POSE_AA_DIM, axisAngleToFrame, frameToAxisAngle } from './frame';
import type { Motion } from './motion';
import { validateMotion } from './motion';
import { type NpyArray, npyScalar, npyToFloat64, parseNpz, writeNpz } from './npy';

const W = 'amass.parseAmassNpz';
const BODY_AA_DIM = 66; // global + 21 body joints

function need(arrays: Map<string, NpyArray>, key: string): NpyArray {
  const a = arrays.get(key);
  if (!a) throw new Error(`${W}: missing key "${key}" (found: ${[...arrays.keys()].join(', ') || 'none'})`);
  return a;
}

/** Parses an AMASS npz into a Motion at its own frame rate. */
export function parseAmassNpz(bytes: ArrayBuffer | Uint8Array): Motion {
  const arrays = parseNpz(bytes, ['poses', 'trans', 'mocap_framerate', 'mocap_frame_rate']);
  const poses = need(arrays, 'poses');
  const trans = need(arrays, 'trans');
  const rate = arrays.get('mocap_framerate') ?? arrays.get('mocap_frame_rate');
  if (!rate) throw new Error(`${W}: missing key "mocap_framerate" (or "mocap_frame_rate")`);
  const fps = npyScalar(rate, `${W}: mocap_framerate`);
  if (!(Number.isFinite(fps) && fps > 0)) throw new Error(`${W}: mocap_framerate ${fps} must be a positive number`);
  if (poses.shape.length !== 2 || poses.shape[1] < BODY_AA_DIM || poses.shape[1] > POSE_AA_DIM || poses.shape[1] % 3 !== 0) {
    throw new Error(`${W}: poses has shape (${poses.shape.join(', ')}), expected (N, 156) or (N, 66..156) in steps of 3`);
  }
  const N = poses.shape[0];
  if (trans.shape.length !== 2 || trans.shape[0] !== N || trans.shape[1] !== 3) {
    throw new Error(`${W}: trans has shape (${trans.shape.join(', ')}), expected (${N}, 3) to match poses`);
  }
  const P = npyToFloat64(poses, `${W}: poses`);
  const X = npyToFloat64(trans, `${W}: trans`);
  for (let i = 0; i < P.length; i++) if (!Number.isFinite(P[i])) throw new Error(`${W}: poses value ${P[i]} at flat index ${i} is not finite`);
  for (let i = 0; i < X.length; i++) if (!Number.isFinite(X[i])) throw new Error(`${W}: trans value ${X[i]} at flat index ${i} is not finite`);
  const D = poses.shape[1];
  const row = new Float64Array(POSE_AA_DIM); // zero-padded hands
  const frames = new Float32Array(N * FRAME_DIM);
  for (let t = 0; t < N; t++) {
    for (let k = 0; k < D; k++) row[k] = P[t * D + k];
    axisAngleToFrame(row, 0, X, 3 * t, frames, t * FRAME_DIM);
  }
  return { fps, numFrames: N, frames };
}

export const AMASS_BETAS = 16;
export const AMASS_DMPLS = 8;

export interface AmassWriteOptions {
  /** Shape coefficients (at most 16; zero-padded to 16). Default all zero. */
  betas?: ArrayLike<number>;
  /** 'neutral' (default), 'male' or 'female'. */
  gender?: 'neutral' | 'male' | 'female';
  compress?: boolean;
}

/**
 * Writes a Motion (SMPL-H rest frames, `trans` as AMASS: pelvis = J_0(betas) + trans) in the AMASS
 * SMPL-H layout: poses float64 (N,156), trans float64 (N,3), betas float64 (16), gender '<U'
 * string, mocap_framerate float64 scalar, dmpls float64 (N,8) zeros (no soft-tissue motion).
 */
export function writeAmassNpz(motion: Motion, opts: AmassWriteOptions = {}): Uint8Array {
  const where = 'amass.writeAmassNpz';
  validateMotion(motion, where);
  const b = opts.betas ? Array.from(opts.betas) : [];
  if (b.length > AMASS_BETAS || b.some((x) => !Number.isFinite(x))) throw new Error(`${where}: betas ${JSON.stringify(b)} must be at most ${AMASS_BETAS} finite numbers`);
  const gender = opts.gender ?? 'neutral';
  if (!['neutral', 'male', 'female'].includes(gender)) throw new Error(`${where}: gender "${gender}" must be neutral, male or female`);
  const N = motion.numFrames;
  const poses = new Float64Array(N * POSE_AA_DIM);
  const trans = new Float64Array(N * 3);
  for (let t = 0; t < N; t++) frameToAxisAngle(motion.frames, t * FRAME_DIM, poses, t * POSE_AA_DIM, trans, 3 * t);
  const betas = new Float64Array(AMASS_BETAS);
  betas.set(b);
  return writeNpz({
    poses: { dtype: '<f8', shape: [N, POSE_AA_DIM], data: poses },
    trans: { dtype: '<f8', shape: [N, 3], data: trans },
    betas: { dtype: '<f8', shape: [AMASS_BETAS], data: betas },
    gender: { dtype: '<U', shape: [], data: new Uint8Array(0), strings: [gender] },
    mocap_framerate: { dtype: '<f8', shape: [], data: Float64Array.of(motion.fps) },
    dmpls: { dtype: '<f8', shape: [N, AMASS_DMPLS], data: new Float64Array(N * AMASS_DMPLS) },
  }, opts.compress ?? true);
}
