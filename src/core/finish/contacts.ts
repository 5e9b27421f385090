/**
 * Foot contacts and the ground estimate (SMPL-H feet: 7/8 ankles, 10/11 balls of the feet).
 *
 * Sole height of a foot joint = its world z minus its rest height above the rest mesh's soles
 * (rest y - soleY): 0 when that part of the foot stands on z = 0 (the convention the training corpus
 * was grounded with, export/retarget.py).
 *
 * Thresholds (stated here, in docs/finishing.md and in the Python twin):
 * - A foot joint is "planted" for the ground estimate when its sole is less than CONTACT_ON_HEIGHT
 *   (5 cm) above the ground estimate carried from the previous step (0 for the first) and its
 *   horizontal speed is below CONTACT_ON_SPEED (0.25 m/s). A step's ground is the median, over its
 *   frames with a planted joint, of the lowest sole height of the four foot joints; a step without
 *   such a frame (a jump, both feet up) keeps the carried ground: only contacts define the offset.
 * - Foot locking (per foot, on the ankle, after re-grounding): contact starts when the ankle's sole
 *   is below CONTACT_ON_HEIGHT (5 cm) and it moves slower than CONTACT_ON_SPEED (0.25 m/s); it
 *   ends when the sole rises above CONTACT_OFF_HEIGHT (7 cm) or the speed exceeds CONTACT_OFF_SPEED
 *   (0.40 m/s) (hysteresis). While in contact the pin stays within LOCK_LEASH (10 cm) of the
 *   generated ankle: a foot the model drags further (the whole body skating) is pulled along at the
 *   generated speed once the leash is taut, never snapped back.
 * Speeds are horizontal, central differences over neighbouring frames (one-sided at the ends of a
 * step; the frame before a step comes from the previous one), in m/s at `fps`.
 */
import { PARENTS } from '../skeleton';
import { TRANS_OFFSET } from '../frame';
import { rot6dToMatrix, type Vec } from '../rotations';

export const CONTACT_ON_HEIGHT = 0.05;
export const CONTACT_OFF_HEIGHT = 0.07;
export const CONTACT_ON_SPEED = 0.25;
export const CONTACT_OFF_SPEED = 0.4;
export const LOCK_LEASH = 0.1;

export const LEFT_HIP = 1, RIGHT_HIP = 2, LEFT_KNEE = 4, RIGHT_KNEE = 5;
export const LEFT_ANKLE = 7, RIGHT_ANKLE = 8, LEFT_BALL = 10, RIGHT_BALL = 11;
/** The foot joints, in the order of every per-foot-joint array here. */
export const FOOT_JOINTS: readonly number[] = [LEFT_ANKLE, RIGHT_ANKLE, LEFT_BALL, RIGHT_BALL];
/** Joints the leg forward kinematics computes (pelvis and both legs), parents first. */
export const LEG_JOINTS: readonly number[] = [0, 1, 2, 4, 5, 7, 8, 10, 11];
/** Slots of the leg FK arrays: indexed by joint id 0..11 (9 world rotation, 3 position floats each). */
export const LEG_SLOTS = 12;

const local = new Float64Array(9);

/**
 * World rotations G (LEG_SLOTS*9) and positions P (LEG_SLOTS*3) of the pelvis and leg joints of
 * the frame at f[o..], by the contracts' forward kinematics (kinematics.ts) restricted to them.
 */
export function legForwardKinematics(f: Vec, o: number, J: ArrayLike<number>, G: Float64Array, P: Float64Array): void {
  rot6dToMatrix(f, o, G, 0);
  P[0] = J[0] + f[o + TRANS_OFFSET]; P[1] = J[1] + f[o + TRANS_OFFSET + 1]; P[2] = J[2] + f[o + TRANS_OFFSET + 2];
  for (let k = 1; k < LEG_JOINTS.length; k++) {
    const j = LEG_JOINTS[k], p = PARENTS[j];
    rot6dToMatrix(f, o + 6 * j, local, 0);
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
}

/** Rest height of each foot joint above the soles (rest y - soleY), in FOOT_JOINTS order. */
export function soleOffsets(J: ArrayLike<number>, soleY: number, out: Float64Array): Float64Array {
  for (let k = 0; k < FOOT_JOINTS.length; k++) out[k] = J[3 * FOOT_JOINTS[k] + 1] - soleY;
  return out;
}

/**
 * Horizontal speeds (m/s) of the 4 foot joints of n frames: feet[i*12 + 3k..] holds foot joint k of
 * frame i (x, y, z). before: the same 12 floats for the frame before (or null). Into speed[i*4 + k].
 */
export function footSpeeds(feet: Float64Array, n: number, before: Float64Array | null, fps: number, speed: Float64Array): void {
  for (let i = 0; i < n; i++) {
    for (let k = 0; k < 4; k++) {
      const c = i * 12 + 3 * k;
      const hasPrev = i > 0 || before !== null;
      const px = i > 0 ? feet[c - 12] : before ? before[3 * k] : 0;
      const py = i > 0 ? feet[c - 11] : before ? before[3 * k + 1] : 0;
      let dx: number, dy: number;
      if (hasPrev && i < n - 1) { dx = (feet[c + 12] - px) / 2; dy = (feet[c + 13] - py) / 2; }
      else if (hasPrev) { dx = feet[c] - px; dy = feet[c + 1] - py; }
      else if (i < n - 1) { dx = feet[c + 12] - feet[c]; dy = feet[c + 13] - feet[c + 1]; }
      else { dx = 0; dy = 0; }
      speed[i * 4 + k] = Math.hypot(dx, dy) * fps;
    }
  }
}

/**
 * The ground (z of the soles) of n frames: median over frames with a planted foot joint (sole within
 * CONTACT_ON_HEIGHT of `prior` and slower than CONTACT_ON_SPEED) of the frame's lowest sole height;
 * `prior` when no frame has one. `scratch` needs n floats. Returns [ground, planted frame count].
 */
export function estimateGround(
  feet: Float64Array, speed: Float64Array, n: number, sole: Float64Array, prior: number, scratch: Float64Array,
): [number, number] {
  let m = 0;
  for (let i = 0; i < n; i++) {
    let planted = false;
    let low = Infinity;
    for (let k = 0; k < 4; k++) {
      const h = feet[i * 12 + 3 * k + 2] - sole[k];
      if (h < low) low = h;
      if (h - prior < CONTACT_ON_HEIGHT && speed[i * 4 + k] < CONTACT_ON_SPEED) planted = true;
    }
    if (planted) scratch[m++] = low;
  }
  if (m === 0) return [prior, 0];
  const v = scratch.subarray(0, m).sort();
  const g = m % 2 === 1 ? v[(m - 1) / 2] : 0.5 * (v[m / 2 - 1] + v[m / 2]);
  return [g, m];
}

/** Contact hysteresis of one foot: the next state from the last, the ankle's sole height and speed. */
export function nextContact(inContact: boolean, soleHeight: number, speed: number): boolean {
  if (inContact) return soleHeight < CONTACT_OFF_HEIGHT && speed < CONTACT_OFF_SPEED;
  return soleHeight < CONTACT_ON_HEIGHT && speed < CONTACT_ON_SPEED;
}
