/**
 * Face-front and zero canonicalization (DESIGN §4) of a motion (T*315 frames) about an anchor frame a.
 *   face-front: R_a = Rz(α) Ry(β) Rx(γ), C = Rz(α)^T (yaw only; pitch and roll stay)
 *   zero:       C = R_a^T
 *   face-front-xy: face-front subtracting only the anchor's x and y (height kept absolute; our models
 *               may, DESIGN §4; the manifest's macvae config `canon` names the one a bundle was trained with).
 *   every frame: R_i' = C R_i, x_i' = C (x_i - x_a); joint rotations unchanged.
 *   inverse:     R_i = C^T R_i', x_i = C^T x_i' + x_a.
 */
import { FRAME_DIM, TRANS_OFFSET, frameCount } from './frame';
import { matMul, matMulTransA, matTranspose, rot6dToMatrix, rotZ, yawZYX } from './rotations';

export interface Canonicalized {
  /** Canonical frames, T*315. */
  frames: Float32Array;
  /** The canonicalizing rotation C, 3x3 row-major. */
  C: Float32Array;
  /** The anchor translation x_a that was subtracted. */
  origin: Float32Array;
}

const Ra = new Float64Array(9);
const Cm = new Float64Array(9);
const Ri = new Float64Array(9);
const Rn = new Float64Array(9);

function checkOut(frames: Float32Array, out: Float32Array | undefined, where: string): Float32Array {
  const res = out ?? new Float32Array(frames.length);
  if (res.length !== frames.length) throw new Error(`${where}: out length ${res.length} != frames length ${frames.length}`);
  return res;
}

/**
 * Applies R' = M R (global orientation) and x' = M (x - pre) + post to every frame; M is row-major
 * 3x3. Canonicalization uses pre = anchor translation, post = 0; its inverse pre = 0, post = origin.
 */
function applyTransform(frames: Float32Array, M: Float64Array, pre: ArrayLike<number>, post: ArrayLike<number>,
  out: Float32Array, where: string, detail = ''): void {
  const T = frames.length / FRAME_DIM;
  for (let t = 0; t < T; t++) {
    const f = t * FRAME_DIM;
    rot6dToMatrix(frames, f, Ri, 0);
    matMul(M, 0, Ri, 0, Rn, 0);
    if (out !== frames) out.set(frames.subarray(f + 6, f + TRANS_OFFSET), f + 6);
    for (let i = 0; i < 6; i++) out[f + i] = Rn[i];
    const dx = frames[f + TRANS_OFFSET] - pre[0];
    const dy = frames[f + TRANS_OFFSET + 1] - pre[1];
    const dz = frames[f + TRANS_OFFSET + 2] - pre[2];
    out[f + TRANS_OFFSET] = M[0] * dx + M[1] * dy + M[2] * dz + post[0];
    out[f + TRANS_OFFSET + 1] = M[3] * dx + M[4] * dy + M[5] * dz + post[1];
    out[f + TRANS_OFFSET + 2] = M[6] * dx + M[7] * dy + M[8] * dz + post[2];
  }
  if (!out.every(Number.isFinite)) throw new Error(`${where}: result is not finite${detail}`);
}

const ZERO3 = [0, 0, 0] as const;

function anchorOf(frames: Float32Array, anchor: number, where: string): number {
  const T = frameCount(frames, where);
  if (!(Number.isInteger(anchor) && anchor >= 0 && anchor < T)) {
    throw new Error(`${where}: anchor ${anchor} is not a frame index in [0, ${T})`);
  }
  return anchor * FRAME_DIM;
}

function canonicalize(frames: Float32Array, anchor: number, zero: boolean, out: Float32Array | undefined, where: string,
  keepHeight = false): Canonicalized {
  const a = anchorOf(frames, anchor, where);
  const res = checkOut(frames, out, where);
  rot6dToMatrix(frames, a, Ra, 0);
  if (zero) matTranspose(Ra, 0, Cm, 0);
  else rotZ(-yawZYX(Ra, 0), Cm, 0);
  const origin = Float32Array.from(frames.subarray(a + TRANS_OFFSET, a + TRANS_OFFSET + 3));
  if (keepHeight) origin[2] = 0;
  applyTransform(frames, Cm, origin, ZERO3, res, where);
  return { frames: res, C: Float32Array.from(Cm), origin };
}

/** Face-front canonicalization: removes only the anchor's yaw. `out` may be `frames` (in place). */
export function faceFrontCanonicalize(frames: Float32Array, anchor: number, out?: Float32Array): Canonicalized {
  return canonicalize(frames, anchor, false, out, 'canonicalize.faceFrontCanonicalize');
}

/** Face-front canonicalization keeping the height: only the anchor's x and y are subtracted. */
export function faceFrontXYCanonicalize(frames: Float32Array, anchor: number, out?: Float32Array): Canonicalized {
  return canonicalize(frames, anchor, false, out, 'canonicalize.faceFrontXYCanonicalize', true);
}

export type CanonName = 'face_front' | 'face_front_xy' | 'zero';

/** The canonicalization a model config's `canon` names (absent: face_front, as every older bundle). */
export function canonicalizerFor(name: unknown): (frames: Float32Array, anchor: number, out?: Float32Array) => Canonicalized {
  if (name === undefined || name === 'face_front') return faceFrontCanonicalize;
  if (name === 'face_front_xy') return faceFrontXYCanonicalize;
  if (name === 'zero') return zeroCanonicalize;
  throw new Error(`canonicalize.canonicalizerFor: canon must be face_front, face_front_xy or zero, got ${JSON.stringify(name)}`);
}

/** Zero canonicalization (the paper's ablation): the anchor's whole orientation becomes identity. */
export function zeroCanonicalize(frames: Float32Array, anchor: number, out?: Float32Array): Canonicalized {
  return canonicalize(frames, anchor, true, out, 'canonicalize.zeroCanonicalize');
}

/** Inverse of either canonicalization: R_i = C^T R_i', x_i = C^T x_i' + origin. `out` may be `frames`. */
export function uncanonicalize(frames: Float32Array, C: ArrayLike<number>, origin: ArrayLike<number>, out?: Float32Array): Float32Array {
  const where = 'canonicalize.uncanonicalize';
  frameCount(frames, where);
  if (C.length !== 9) throw new Error(`${where}: C has ${C.length} entries, expected 9`);
  if (origin.length !== 3) throw new Error(`${where}: origin has ${origin.length} entries, expected 3`);
  const res = checkOut(frames, out, where);
  const Ct = new Float64Array(9);
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) Ct[3 * r + c] = C[3 * c + r];
  applyTransform(frames, Ct, ZERO3, origin, res, where, ` (C = [${Array.from(C).join(', ')}])`);
  return res;
}

/** Relative rotation C^T C' check helper: true when C is orthonormal with det +1 (within tol). */
export function isRotationMatrix(C: ArrayLike<number>, tol = 1e-5): boolean {
  if (C.length !== 9) return false;
  const M = Float64Array.from(C);
  const P = matMulTransA(M, 0, M, 0, new Float64Array(9), 0);
  for (let i = 0; i < 9; i++) if (Math.abs(P[i] - (i % 4 === 0 ? 1 : 0)) > tol) return false;
  const det = M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
  return Math.abs(det - 1) <= tol;
}
