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
 *   horizontal speed is below CONTACT_ON_SPEED (0.5 m/s). A step's ground is the median, over its
 *   frames with a planted joint, of the lowest sole height of the four foot joints; a step without
 *   such a frame (a jump, both feet up) keeps the carried ground: only contacts define the offset.
 * - Foot locking (per foot, on the ankle, after re-grounding): contact starts when the ankle's sole
 *   is below CONTACT_ON_HEIGHT (5 cm) and it moves slower than CONTACT_ON_SPEED (0.5 m/s); it
 *   ends when the sole rises above CONTACT_OFF_HEIGHT (7 cm) or the speed exceeds CONTACT_OFF_SPEED
 *   (0.8 m/s) (hysteresis). While in contact the pin stays within LOCK_LEASH (30 cm) of the
 *   generated ankle: a foot the model drags further (the whole body skating) is pulled along at the
 *   generated speed once the leash is taut, never snapped back. While its weight is above 0 the pin
 *   also stays within reach of the leg (LOCK_REACH x hip-knee + knee-ankle from the hip, `reachPin`):
 *   a pin out of reach straightens the leg and lifts the foot off the floor (measured on the bundled
 *   MACVAE: the lowest foot rose from 1.1 cm at step 2 to 2.1 cm at step 20 with the 30 cm leash alone).
 *   A foot at full weight whose pin is out of reach steps to the generated ankle (STEP_FRAMES, STEP_LIFT).
 * Speeds are horizontal, central differences over neighbouring frames (one-sided at the ends of a
 * step; the frame before a step comes from the previous one), in m/s at `fps`.
 */

export const CONTACT_ON_HEIGHT = 0.05;
export const CONTACT_OFF_HEIGHT = 0.07;
export const CONTACT_ON_SPEED = 0.5;
export const CONTACT_OFF_SPEED = 0.8;
export const LOCK_LEASH = 0.3;
/** A pin stays within this fraction of the leg's length (hip - knee - ankle) of the hip. */
export const LOCK_REACH = 1.0;
/**
 * A fully locked foot whose pin leaves the leg's reach takes a step instead of sliding: over
 * STEP_FRAMES frames the ankle moves from the pin to the generated ankle (smoothstep), lifted by
 * STEP_LIFT * sin(pi u), and is planted there again; one foot at a time (while the other steps, `reachPin`
 * pulls the pin along). (A reach-clamped pin slid at the body's drift
 * speed: ACTOR's gliding walk kept a finished foot skate of 1.2-2.0 x real; with steps 0.5-1.0 x.)
 */
export const STEP_FRAMES = 4;
export const STEP_LIFT = 0.04;

export const LEFT_HIP = 1, RIGHT_HIP = 2, LEFT_KNEE = 4, RIGHT_KNEE = 5;
export const LEFT_ANKLE = 7, RIGHT_ANKLE = 8, LEFT_BALL = 10, RIGHT_BALL = 11;
/** The foot joints, in the order of every per-foot-joint array here. */
export const FOOT_JOINTS: readonly number[] = [LEFT_ANKLE, RIGHT_ANKLE, LEFT_BALL, RIGHT_BALL];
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

/**
 * |pinned ankle - hip|^2 - r^2 for an ankle at (px, py, tz), r = LOCK_REACH x (hip-knee + knee-ankle)
 * of foot `side` in P (joint positions before any IK): > 0 when the pin is out of the leg's reach.
 */
export function reachExcess(P: Float64Array, side: number, px: number, py: number, tz: number): number {
  const h = 3 * (1 + side), k = 3 * (4 + side), a = 3 * (7 + side);
  const r = LOCK_REACH * (Math.hypot(P[k] - P[h], P[k + 1] - P[h + 1], P[k + 2] - P[h + 2])
    + Math.hypot(P[a] - P[k], P[a + 1] - P[k + 1], P[a + 2] - P[k + 2]));
  const dx = px - P[h], dy = py - P[h + 1], dz = tz - P[h + 2];
  return dx * dx + dy * dy + dz * dz - r * r;
}

/**
 * Keeps the pin of foot `side` (pin[o], pin[o + 1]: x, y) within reach of its leg: when the pinned
 * ankle (at height tz) is further than LOCK_REACH x (hip-knee + knee-ankle) from the hip, the pin
 * moves horizontally toward the generated ankle, just far enough (or all the way when even that is
 * out of reach). P: the frame's joint positions (kinematics.forwardKinematics, before any IK).
 */
export function reachPin(pin: Float64Array, o: number, P: Float64Array, side: number, tz: number): void {
  const h = 3 * (1 + side), a = 3 * (7 + side);
  const c = reachExcess(P, side, pin[o], pin[o + 1], tz);
  if (c <= 0) return;
  const dx = pin[o] - P[h], dy = pin[o + 1] - P[h + 1];
  const ex = P[a] - pin[o], ey = P[a + 1] - pin[o + 1];
  const e2 = ex * ex + ey * ey;
  const hb = dx * ex + dy * ey; // half the linear coefficient of |d + lambda e|^2 + dz^2 - r^2
  const disc = hb * hb - e2 * c;
  const lam = !(e2 > 1e-12 && disc >= 0) ? 1 : Math.min(1, Math.max(0, (-hb - Math.sqrt(disc)) / e2));
  pin[o] += lam * ex;
  pin[o + 1] += lam * ey;
}
