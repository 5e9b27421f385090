/**
 * Seam inertialization (Bollo, "Inertialization: High-Performance Animation Transitions in Gears of
 * War", GDC 2018): at a step boundary the offset between where the previous motion was heading and
 * the new step decays to zero with a quintic polynomial, so the shown motion keeps the previous
 * position AND velocity at the seam and then blends into the new step within N frames.
 *
 * Settle frames: the new step is joined at its frame s + K (K = SEAM_SETTLE_FRAMES = 3, fewer in a
 * very short step), not at s. Measured on the bundled MACVAE (bench/finish.mjs), the first three
 * generated frames still move 1-9 cm per frame (mean over joints; single joints up to 40 cm) where
 * the frames after move 0.1-0.3 cm: the postprocessor's 5-frame convolution reaches back into S_p.
 * Frames s .. s+K-1 are taken as frame s+K moved back at its own velocity (constant velocity), so
 * the glitch is not blended in; from s+K on the generated frames are used as they are.
 *
 * For every channel (the 52 rotation slots and the root translation), with a = s + K:
 *   v_tgt   = the new step's velocity (frames a -> a+1), v_src = the previous motion's (s-2 -> s-1),
 *   target  = tgt(s + i) = frame a moved back by (K - i) v_tgt for i < K, frame s + i after
 *             (rotations: exp(-(K - i) w_tgt) q_a; w = log(q_b q_a^-1), the per-frame rotation vector),
 *   source  = frame s-1 moved on by the mean (v_src + v_tgt) / 2, where frame s would be if the two
 *             motions were one smooth motion (exact for constant acceleration, so a seam that is
 *             already smooth gets no offset); rotations: q_ext = exp((w_src + w_tgt) / 2) q_{s-1},
 *   offset  = source - tgt(s) (rotations: q_off = q_ext tgt(s)^-1, shortest arc, as a rotation
 *             vector r0 = |r0| u), x0 = |r0|, v0 = (v_src - v_tgt) . u   (per frame),
 *   shown(s + i) = offset(i) (+) tgt(s + i), offset(i) = u x(i), x(i) the quintic below.
 * Rotations are local (parent frame) and composed on the left: R = exp(u x(i)) R_tgt.
 *
 * Quintic (Bollo): v0 > 0 (moving away) is set to 0; t1 = min(N, -5 x0 / v0) (no overshoot);
 * a0 = max(0, (-8 v0 t1 - 20 x0) / t1^2);
 *   x(t) = A t^5 + B t^4 + C t^3 + a0/2 t^2 + v0 t + x0 for t < t1, 0 after, with
 *   A = -(a0 t1^2 + 6 v0 t1 + 12 x0) / (2 t1^5), B = (3 a0 t1^2 + 16 v0 t1 + 30 x0) / (2 t1^4),
 *   C = -(3 a0 t1^2 + 12 v0 t1 + 20 x0) / (2 t1^3)   (x, x', x'' all 0 at t1).
 * N (seamFrames) follows the step's transition length; frames from s + max(K, t1) on are the
 * generated ones bit for bit.
 *
 * No allocation: parameters go into caller-owned Float64Arrays.
 */
import { TRANS_OFFSET } from '../frame';
import { axisAngleToMatrix, axisAngleToQuat, matMul, matrixToQuat, quatToAxisAngle, rot6dToMatrix, type Vec } from '../rotations';

/** Shortest and longest decay (frames): N = clamp(transition length, MIN, MAX), at most the step length - 1. */
export const SEAM_MIN_FRAMES = 6;
export const SEAM_MAX_FRAMES = 20;

/** Generated frames at a step start that are replaced by the settled frame moved back (see above). */
export const SEAM_SETTLE_FRAMES = 3;

/**
 * A seam is left alone (no settle, no offset) when each of its raw frames s .. s+K (K settle frames)
 * moves the joints (mean over the 52) at most this many times the frame step s-2 -> s-1: the new
 * motion slows down from the old one without a pop (ACTOR + interpolation's halting transitions, where
 * inertializing tripled the seam jump). At 1.2 the rule also let through MACVAE seams that pop about as
 * far as the motion before them moves and then freeze: on the 216 test boundaries (diagnostic in
 * docs/finishing.md) 0.5 took the finished seam jump from 1.18 to 0.41 cm on issue #15's candidate 7
 * and from 0.58 to 0.48 cm on the shipped MACVAE, and ACTOR + interpolation's stayed at 0.36 cm.
 */
export const SEAM_CONTINUOUS_RATIO = 0.5;

/** Settle frames K of a step of `stepLen` frames (the anchor s + K and the frame after it must exist). */
export function settleFrames(stepLen: number): number {
  return Math.max(0, Math.min(SEAM_SETTLE_FRAMES, stepLen - 2));
}

/** Decay length N of a step with `transLen` transition frames and `stepLen` frames in all. */
export function seamFrames(transLen: number, stepLen: number): number {
  const n = Math.min(SEAM_MAX_FRAMES, Math.max(SEAM_MIN_FRAMES, Math.round(transLen)));
  return Math.max(1, Math.min(n, stepLen - 1));
}

/** Floats per decay record: x0, v0, a0, t1, A, B, C. */
export const DECAY_SIZE = 7;

/**
 * Bollo's quintic for a magnitude x0 >= 0 closing at rate v0 (per frame) within n frames, into
 * out[oo..oo+7). x0 = 0 gives a decay that is 0 everywhere.
 */
export function writeDecay(x0: number, v0: number, n: number, out: Float64Array, oo = 0): void {
  let v = v0 > 0 ? 0 : v0;
  let t1 = n;
  if (!(x0 > 0) || !(n > 0)) {
    for (let i = 0; i < DECAY_SIZE; i++) out[oo + i] = 0;
    return;
  }
  if (v < 0) t1 = Math.min(t1, (-5 * x0) / v);
  if (!(t1 > 1e-9)) { t1 = 1e-9; v = 0; }
  const t2 = t1 * t1, t3 = t2 * t1;
  const a0 = Math.max(0, (-8 * v * t1 - 20 * x0) / t2);
  out[oo] = x0;
  out[oo + 1] = v;
  out[oo + 2] = a0;
  out[oo + 3] = t1;
  out[oo + 4] = -(a0 * t2 + 6 * v * t1 + 12 * x0) / (2 * t3 * t2);
  out[oo + 5] = (3 * a0 * t2 + 16 * v * t1 + 30 * x0) / (2 * t2 * t2);
  out[oo + 6] = -(3 * a0 * t2 + 12 * v * t1 + 20 * x0) / (2 * t3);
}

/** The decay's value at frame t (>= 0). */
export function decayAt(d: Float64Array, o: number, t: number): number {
  const x0 = d[o], t1 = d[o + 3];
  if (!(x0 > 0) || t >= t1) return 0;
  const t2 = t * t;
  return ((d[o + 4] * t + d[o + 5]) * t + d[o + 6]) * t2 * t + 0.5 * d[o + 2] * t2 + d[o + 1] * t + x0;
}

/** Channels: 52 rotation slots + the root translation (channel 52). */
export const SEAM_CHANNELS = 53;
/** Floats per channel record: offset axis u (3), the decay (7), the target velocity (3). */
export const SEAM_RECORD = 3 + DECAY_SIZE + 3;
export const SEAM_PARAMS_SIZE = SEAM_CHANNELS * SEAM_RECORD;
const VEL = 3 + DECAY_SIZE;

const qa = new Float64Array(4), qb = new Float64Array(4), qc = new Float64Array(4), qd = new Float64Array(4);
const qe = new Float64Array(4), qt = new Float64Array(4);
const m = new Float64Array(9);
const wSrc = new Float64Array(3), wTgt = new Float64Array(3), r = new Float64Array(3);

/** out = a * conj(b) (unit quaternions, w x y z). */
function mulConj(a: Vec, b: Vec, out: Vec): void {
  const aw = a[0], ax = a[1], ay = a[2], az = a[3];
  const bw = b[0], bx = -b[1], by = -b[2], bz = -b[3];
  out[0] = aw * bw - ax * bx - ay * by - az * bz;
  out[1] = aw * bx + ax * bw + ay * bz - az * by;
  out[2] = aw * by - ax * bz + ay * bw + az * bx;
  out[3] = aw * bz + ax * by - ay * bx + az * bw;
}

/** out = a * b. */
function mul(a: Vec, b: Vec, out: Vec): void {
  const aw = a[0], ax = a[1], ay = a[2], az = a[3];
  const bw = b[0], bx = b[1], by = b[2], bz = b[3];
  out[0] = aw * bw - ax * bx - ay * by - az * bz;
  out[1] = aw * bx + ax * bw + ay * bz - az * by;
  out[2] = aw * by - ax * bz + ay * bw + az * bx;
  out[3] = aw * bz + ax * by - ay * bx + az * bw;
}

function quatOf6d(f: Vec, o: number, out: Vec): void {
  rot6dToMatrix(f, o, m, 0);
  matrixToQuat(m, 0, out, 0);
}

/**
 * Seam parameters of every channel into `params` (SEAM_PARAMS_SIZE floats).
 * prev2/prev1: the two shown (seamed) frames before the seam (prev2 may be null: no source
 * velocity); anchor/next: the generated frames s + K and s + K + 1 (next may be null: no target
 * velocity); k: the settle frames K; n: the decay length N.
 * Returns the frame count from s after which every channel is the generated one (max(K, t1)).
 */
export function seamParams(
  prev2: Vec | null, o2: number, prev1: Vec, o1: number, anchor: Vec, oa: number, next: Vec | null, on: number,
  k: number, n: number, params: Float64Array,
): number {
  let span = k;
  for (let c = 0; c < SEAM_CHANNELS - 1; c++) {
    const p = c * SEAM_RECORD;
    quatOf6d(prev1, o1 + 6 * c, qa);
    if (prev2) { quatOf6d(prev2, o2 + 6 * c, qb); mulConj(qa, qb, qc); quatToAxisAngle(qc, 0, wSrc, 0); } else wSrc.fill(0);
    quatOf6d(anchor, oa + 6 * c, qb);
    if (next) { quatOf6d(next, on + 6 * c, qc); mulConj(qc, qb, qd); quatToAxisAngle(qd, 0, wTgt, 0); } else wTgt.fill(0);
    params[p + VEL] = wTgt[0]; params[p + VEL + 1] = wTgt[1]; params[p + VEL + 2] = wTgt[2];
    // target at s: the anchor moved back K frames
    r[0] = -k * wTgt[0]; r[1] = -k * wTgt[1]; r[2] = -k * wTgt[2];
    axisAngleToQuat(r, 0, qc, 0);
    mul(qc, qb, qt);
    // source: frame s-1 moved on by the mean velocity
    r[0] = 0.5 * (wSrc[0] + wTgt[0]); r[1] = 0.5 * (wSrc[1] + wTgt[1]); r[2] = 0.5 * (wSrc[2] + wTgt[2]);
    axisAngleToQuat(r, 0, qc, 0);
    mul(qc, qa, qd);
    mulConj(qd, qt, qe); // offset q_ext tgt(s)^-1
    quatToAxisAngle(qe, 0, r, 0); // shortest arc, angle in [0, pi]
    const x0 = Math.hypot(r[0], r[1], r[2]);
    writeOffset(params, p, x0, wSrc[0] - wTgt[0], wSrc[1] - wTgt[1], wSrc[2] - wTgt[2], n);
    span = Math.max(span, params[p + 6]);
  }
  const p = (SEAM_CHANNELS - 1) * SEAM_RECORD;
  let x0 = 0;
  for (let c = 0; c < 3; c++) {
    const vs = prev2 ? prev1[o1 + TRANS_OFFSET + c] - prev2[o2 + TRANS_OFFSET + c] : 0;
    const vt = next ? next[on + TRANS_OFFSET + c] - anchor[oa + TRANS_OFFSET + c] : 0;
    params[p + VEL + c] = vt;
    r[c] = prev1[o1 + TRANS_OFFSET + c] + 0.5 * (vs + vt) - (anchor[oa + TRANS_OFFSET + c] - k * vt);
    wSrc[c] = vs - vt;
    x0 += r[c] * r[c];
  }
  writeOffset(params, p, Math.sqrt(x0), wSrc[0], wSrc[1], wSrc[2], n);
  return Math.max(span, params[p + 6]);
}

/** The offset axis r / x0 and its decay at rate dv . u into the channel record at p. */
function writeOffset(params: Float64Array, p: number, x0: number, dvx: number, dvy: number, dvz: number, n: number): void {
  if (x0 > 1e-9) {
    const ux = r[0] / x0, uy = r[1] / x0, uz = r[2] / x0;
    params[p] = ux; params[p + 1] = uy; params[p + 2] = uz;
    writeDecay(x0, dvx * ux + dvy * uy + dvz * uz, n, params, p + 3);
  } else {
    params[p] = 0; params[p + 1] = 0; params[p + 2] = 0;
    writeDecay(0, 0, n, params, p + 3);
  }
}

const rOff = new Float64Array(9), rRaw = new Float64Array(9), rOut = new Float64Array(9), rTmp = new Float64Array(9);
const aa = new Float64Array(3);

/**
 * Writes the shown frame s + i into f[o..o+315): for i < k the anchor frame (at anchor[oa..], which
 * must not be f's frame o) moved back, then the seam offset at i. Channels whose offset is 0 at
 * i >= k keep their values bit for bit.
 */
export function applySeam(params: Float64Array, i: number, k: number, anchor: Vec, oa: number, f: Vec, o: number): void {
  const back = i < k ? k - i : 0;
  for (let c = 0; c < SEAM_CHANNELS - 1; c++) {
    const p = c * SEAM_RECORD;
    const x = decayAt(params, p + 3, i);
    if (x === 0 && back === 0) continue;
    if (back > 0) {
      aa[0] = -back * params[p + VEL]; aa[1] = -back * params[p + VEL + 1]; aa[2] = -back * params[p + VEL + 2];
      axisAngleToMatrix(aa, 0, rTmp, 0);
      rot6dToMatrix(anchor, oa + 6 * c, rOff, 0);
      matMul(rTmp, 0, rOff, 0, rRaw, 0);
    } else {
      rot6dToMatrix(f, o + 6 * c, rRaw, 0);
    }
    aa[0] = params[p] * x; aa[1] = params[p + 1] * x; aa[2] = params[p + 2] * x;
    axisAngleToMatrix(aa, 0, rOff, 0);
    matMul(rOff, 0, rRaw, 0, rOut, 0);
    for (let q = 0; q < 6; q++) f[o + 6 * c + q] = rOut[q];
  }
  const p = (SEAM_CHANNELS - 1) * SEAM_RECORD;
  const x = decayAt(params, p + 3, i);
  const t = o + TRANS_OFFSET;
  if (back > 0) {
    for (let q = 0; q < 3; q++) f[t + q] = anchor[oa + TRANS_OFFSET + q] - back * params[p + VEL + q] + params[p + q] * x;
  } else if (x !== 0) {
    f[t] += params[p] * x; f[t + 1] += params[p + 1] * x; f[t + 2] += params[p + 2] * x;
  }
}
