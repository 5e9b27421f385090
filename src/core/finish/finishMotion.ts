/**
 * Motion finishing: a pure, causal pass over generated frames and their step boundaries, for display
 * and export only (the model's recurrence keeps conditioning on the raw frames). Docs:
 * docs/finishing.md; Python twin: export/finishing/finish.py (parity: tests/fixtures/finish.json).
 *
 * Per step k (frames [start_k, start_k+1)), in order, each stage on the output of the one before:
 * 1. seams   (inertialize.ts): a seam whose raw frames s .. s+K each move the joints no more than
 *            SEAM_CONTINUOUS_RATIO (0.5) times the frame step before it is left alone (it slows down
 *            without a pop, e.g. an interpolated transition); otherwise step k starts where the shown step k-1 was heading; the offset
 *            decays to zero within N = seamFrames(transition length) frames; the first
 *            SEAM_SETTLE_FRAMES generated frames are replaced by the settled one moved back.
 *            Rotations and the root.
 * 2. ground  (contacts.ts): the step's ground g_k = median lowest sole height on planted frames
 *            (the carried ground when none, e.g. a jump); the root is lifted by -g_k. From step 1 on
 *            the lift moves from the previous step's (position and velocity) to -g_k with the same
 *            quintic over N frames: no vertical jump between steps.
 * 3. feet    (contacts.ts + twoBoneIK.ts): each foot in contact (hysteresis on the ankle) is pinned
 *            where the contact began (horizontally, on a LOCK_LEASH and within the leg's reach; its sole kept at or above the
 *            floor), with a weight that blends in over FOOT_BLEND_IN and out over FOOT_BLEND_OUT frames.
 * Stages 1 and 2 see the pre-IK frames of step k-1 (the seam is inertialized on the seamed stream,
 * the lift is added on top), so each stage's state carries over exactly. Every stage uses only frames
 * up to the end of the current step: finishing step k needs steps < k finished, not steps > k, so
 * finishing incrementally as steps arrive equals finishing the whole motion at once.
 *
 * `MotionFinisher` keeps the state at each step start and preallocated scratch (nothing allocated
 * per frame); `finishMotion` is the one-call form.
 */
import { lowestRestY } from '../body';
import { FRAME_DIM, TRANS_OFFSET } from '../frame';
import { forwardKinematics } from '../kinematics';
import { NUM_JOINTS, PARENTS, assertSmplhParents } from '../skeleton';
import { FOOT_JOINTS, LOCK_LEASH, STEP_FRAMES, STEP_LIFT, estimateGround, footSpeeds, nextContact, reachExcess, reachPin, soleOffsets } from './contacts';
import { DECAY_SIZE, SEAM_CONTINUOUS_RATIO, SEAM_PARAMS_SIZE, applySeam, decayAt, seamFrames, seamParams, settleFrames, writeDecay } from './inertialize';
import type { FinishOptions } from './options';
import { solveLegIK } from './twoBoneIK';

/** Foot lock blend (frames): weight 0 -> 1 over BLEND_IN after contact starts, 1 -> 0 over BLEND_OUT after it ends. */
export const FOOT_BLEND_IN = 2;
export const FOOT_BLEND_OUT = 5;
export const FPS = 20;

/** What finishing needs of a body: rest joints (52*3, body frame, Y up) and the soles' rest height. */
export interface FinishBody {
  restJoints: ArrayLike<number>;
  /** Body-frame y of the rest mesh's soles (its lowest vertex). */
  soleY: number;
}

/** The finishing body of a Body: its rest joints and lowest rest vertex. */
export function finishBodyOf(body: { parents: ArrayLike<number>; restJoints: Float32Array; positions: Float32Array }): FinishBody {
  assertSmplhParents(body.parents, 'finish.finishBodyOf');
  return { restJoints: body.restJoints, soleY: lowestRestY(body.positions, 'finish.finishBodyOf') };
}

/** One generated step: its first frame in the motion and its transition length (0 for ACTOR's first). */
export interface FinishStep {
  start: number;
  transLen: number;
}

/** What finishing did to one step. */
export interface StepFinishReport {
  step: number;
  /** Largest joint displacement at the seam frame (seams stage), cm; 0 for the first step. */
  seamCm: number;
  /** Lift the step's ground needed (after its blend), cm; + up. */
  groundLiftCm: number;
  /** Frames with a planted foot joint (ground estimate). */
  plantedFrames: number;
  /** Largest ankle move by foot locking, cm. */
  footLockCm: number;
  /** Frames with a locked foot (either). */
  lockedFrames: number;
  /** Steps taken by a locked foot whose pin left the leg's reach (contacts.STEP_FRAMES). */
  footSteps: number;
}

// State at a step start (float64 record): where each stage left off at the end of the step before.
const S_HAS = 0; // 1 when a step came before
const S_TAIL = 1; // the seamed (pre-ground, pre-IK) frames s-2 and s-1: 2 * 315
const S_TAIL_N = S_TAIL + 2 * FRAME_DIM; // how many of them exist (1 or 2)
const S_GROUND = S_TAIL_N + 1; // ground estimate (seamed space)
const S_LIFT = S_GROUND + 1; // lift at frame s-1
const S_LIFT_V = S_LIFT + 1; // lift velocity (per frame) at s-1
const S_FEET = S_LIFT_V + 1; // seamed foot joint positions of frame s-1: 4 * 3
const S_FOOT = S_FEET + 12; // per foot: contact, weight, pin x, pin y, step frames left, step start x, y (FOOT_REC each)
const FOOT_REC = 7;
const STATE = S_FOOT + 2 * FOOT_REC;

function smooth(w: number): number {
  return w * w * (3 - 2 * w);
}

/**
 * One frame of a foot's step (st[b + 4] frames left, from st[b + 5], st[b + 6]): the ankle target into
 * out[0..2]; on the step's last frame the foot is planted again under the generated ankle.
 */
function stepTarget(st: Float64Array, b: number, ax: number, ay: number, tzs: number, out: Float64Array): void {
  const left = --st[b + 4];
  const u = 1 - left / STEP_FRAMES;
  const su = smooth(u);
  out[0] = st[b + 5] + su * (ax - st[b + 5]);
  out[1] = st[b + 6] + su * (ay - st[b + 6]);
  out[2] = left > 0 ? tzs + STEP_LIFT * Math.sin(Math.PI * u) : tzs;
  if (left === 0) { st[b] = 1; st[b + 1] = 1; st[b + 2] = ax; st[b + 3] = ay; }
}

export class MotionFinisher {
  private readonly sole = new Float64Array(4);
  private readonly seam = new Float64Array(SEAM_PARAMS_SIZE);
  private readonly liftDecay = new Float64Array(DECAY_SIZE);
  private readonly G = new Float64Array(NUM_JOINTS * 9);
  private readonly P = new Float64Array(NUM_JOINTS * 3);
  private readonly target = new Float64Array(3);
  private readonly fkRot = new Float64Array(NUM_JOINTS * 9);
  private readonly fkA = new Float64Array(NUM_JOINTS * 3);
  private readonly fkB = new Float64Array(NUM_JOINTS * 3);
  private readonly skel: { parents: Int32Array; restJoints: Float32Array };
  private work = new Float64Array(0);
  private feet = new Float64Array(0);
  private speed = new Float64Array(0);
  private lift = new Float64Array(0);
  private scratch = new Float64Array(0);
  private states = new Float64Array(0);
  private reports: StepFinishReport[] = [];
  private validSteps = 0;
  private key = '';
  readonly fps: number;

  constructor(body: FinishBody, opts: { fps?: number } = {}) {
    if (body.restJoints.length !== NUM_JOINTS * 3) {
      throw new Error(`finish: restJoints has ${body.restJoints.length} values, expected ${NUM_JOINTS * 3}`);
    }
    if (!Number.isFinite(body.soleY)) throw new Error(`finish: soleY ${body.soleY} is not a number`);
    // float32 rest joints, as the body stores them (the Python twin rounds them the same way)
    this.skel = { parents: Int32Array.from(PARENTS), restJoints: Float32Array.from(body.restJoints) };
    soleOffsets(this.skel.restJoints, body.soleY, this.sole);
    this.fps = opts.fps ?? FPS;
  }

  private ensure(stepLen: number, steps: number): void {
    if (this.work.length < stepLen * FRAME_DIM) {
      const n = Math.max(stepLen, 128);
      this.work = new Float64Array(n * FRAME_DIM);
      this.feet = new Float64Array(n * 12);
      this.speed = new Float64Array(n * 4);
      this.lift = new Float64Array(n);
      this.scratch = new Float64Array(n);
    }
    if (this.states.length < (steps + 1) * STATE) {
      const s = new Float64Array(Math.max(steps + 1, 65) * STATE);
      s.set(this.states.subarray(0, Math.min(this.states.length, s.length)));
      this.states = s;
    }
  }

  /** Forgets the carried state: the next `finish` starts from step 0. */
  invalidate(): void {
    this.validSteps = 0;
  }

  /**
   * Finishes `frames` (T*315, raw) into `out` (T*315) from step `fromStep` on; frames of earlier
   * steps in `out` must be the ones a previous call wrote with the same options and raw frames
   * (otherwise the finisher starts over: `fromStep` is lowered to what it still has).
   * Returns the reports of every step (earlier ones from before).
   */
  finish(frames: Float32Array, steps: readonly FinishStep[], options: FinishOptions, out: Float32Array, fromStep = 0): StepFinishReport[] {
    const T = frames.length / FRAME_DIM;
    if (!Number.isInteger(T)) throw new Error(`finish: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
    if (out.length < frames.length) throw new Error(`finish: out holds ${out.length} values, frames ${frames.length}`);
    checkSteps(steps, T);
    const key = `${options.seams ? 1 : 0}${options.ground ? 1 : 0}${options.feet ? 1 : 0}`;
    if (key !== this.key) { this.key = key; this.validSteps = 0; }
    const k0 = Math.max(0, Math.min(fromStep, this.validSteps, steps.length));
    let longest = 1;
    for (let k = 0; k < steps.length; k++) longest = Math.max(longest, stepEnd(steps, k, T) - steps[k].start);
    this.ensure(longest, steps.length);
    if (k0 === 0) this.states.fill(0, 0, STATE);
    this.reports.length = k0;
    for (let k = k0; k < steps.length; k++) {
      this.reports.push(this.finishStep(frames, steps, k, T, options, out));
    }
    this.validSteps = steps.length;
    return this.reports.slice();
  }

  /**
   * True when the seam is already continuous: each of the raw frames s .. s+K (K settle frames) moves
   * the joints (mean over the 52) at most SEAM_CONTINUOUS_RATIO times the frame step s-2 -> s-1 of the
   * shown motion (the seamed frames kept in the state). Such a seam is left alone. False without two
   * frames before.
   */
  private continuous(st: Float64Array, si: number, W: Float64Array, K: number): boolean {
    if (st[si + S_TAIL_N] !== 2) return false;
    let A = this.fkA, B = this.fkB, C = this.P;
    forwardKinematics(this.skel, st, si + S_TAIL, this.fkRot, A);
    forwardKinematics(this.skel, st, si + S_TAIL + FRAME_DIM, this.fkRot, B);
    const limit = SEAM_CONTINUOUS_RATIO * meanMove(A, B);
    for (let i = 0; i <= K; i++) {
      forwardKinematics(this.skel, W, i * FRAME_DIM, this.fkRot, C);
      if (meanMove(B, C) > limit) return false;
      A = B; B = C; C = A;
    }
    return true;
  }

  private finishStep(frames: Float32Array, steps: readonly FinishStep[], k: number, T: number, opt: FinishOptions, out: Float32Array): StepFinishReport {
    const s = steps[k].start, e = stepEnd(steps, k, T), n = e - s;
    const st = this.states, si = k * STATE, so = (k + 1) * STATE;
    const W = this.work, F = this.feet, V = this.speed, L = this.lift, G = this.G, P = this.P;
    const has = st[si + S_HAS] === 1;
    const rep: StepFinishReport = { step: k, seamCm: 0, groundLiftCm: 0, plantedFrames: 0, footLockCm: 0, lockedFrames: 0, footSteps: 0 };
    for (let i = 0; i < n * FRAME_DIM; i++) W[i] = frames[s * FRAME_DIM + i];
    const N = seamFrames(steps[k].transLen, n);

    // 1. seams
    if (opt.seams && has && !this.continuous(st, si, W, settleFrames(n))) {
      const two = st[si + S_TAIL_N] === 2;
      const K = settleFrames(n);
      const span = seamParams(two ? st : null, si + S_TAIL, st, si + S_TAIL + FRAME_DIM, W, K * FRAME_DIM, K + 1 < n ? W : null, (K + 1) * FRAME_DIM, K, N, this.seam);
      const upto = Math.min(n, Math.ceil(span));
      for (let i = 0; i < upto; i++) applySeam(this.seam, i, K, W, K * FRAME_DIM, W, i * FRAME_DIM);
      forwardKinematics(this.skel, frames, s * FRAME_DIM, this.fkRot, this.fkA);
      forwardKinematics(this.skel, W, 0, this.fkRot, this.fkB);
      let worst = 0;
      for (let j = 0; j < NUM_JOINTS; j++) {
        worst = Math.max(worst, Math.hypot(this.fkA[3 * j] - this.fkB[3 * j], this.fkA[3 * j + 1] - this.fkB[3 * j + 1], this.fkA[3 * j + 2] - this.fkB[3 * j + 2]));
      }
      rep.seamCm = worst * 100;
    }
    // the seamed tail for the next step
    if (n >= 2) {
      st.set(W.subarray((n - 2) * FRAME_DIM, n * FRAME_DIM), so + S_TAIL);
      st[so + S_TAIL_N] = 2;
    } else {
      if (has) st.copyWithin(so + S_TAIL, si + S_TAIL + FRAME_DIM, si + S_TAIL + 2 * FRAME_DIM);
      st.set(W.subarray(0, FRAME_DIM), so + S_TAIL + FRAME_DIM);
      st[so + S_TAIL_N] = has ? 2 : 1;
    }
    // foot joint positions and speeds of the seamed frames
    for (let i = 0; i < n; i++) {
      forwardKinematics(this.skel, W, i * FRAME_DIM, G, P);
      for (let q = 0; q < 4; q++) {
        const j = FOOT_JOINTS[q];
        F[i * 12 + 3 * q] = P[3 * j]; F[i * 12 + 3 * q + 1] = P[3 * j + 1]; F[i * 12 + 3 * q + 2] = P[3 * j + 2];
      }
    }
    footSpeeds(F, n, has ? st.subarray(si + S_FEET, si + S_FEET + 12) : null, this.fps, V);
    for (let q = 0; q < 12; q++) st[so + S_FEET + q] = F[(n - 1) * 12 + q];

    // 2. ground
    const prior = has ? st[si + S_GROUND] : 0;
    let ground = 0;
    if (opt.ground) {
      const [g, planted] = estimateGround(F, V, n, this.sole, prior, this.scratch);
      ground = g;
      rep.plantedFrames = planted;
    }
    const target = -ground;
    if (opt.ground && has) {
      const x0 = st[si + S_LIFT] - target, v0 = st[si + S_LIFT_V];
      const sign = x0 < 0 ? -1 : 1;
      writeDecay(Math.abs(x0), v0 * sign, N, this.liftDecay, 0);
      for (let i = 0; i < n; i++) L[i] = target + sign * decayAt(this.liftDecay, 0, i);
    } else {
      for (let i = 0; i < n; i++) L[i] = target;
    }
    if (opt.ground) for (let i = 0; i < n; i++) W[i * FRAME_DIM + TRANS_OFFSET + 2] += L[i];
    st[so + S_GROUND] = opt.ground ? ground : 0;
    st[so + S_LIFT] = L[n - 1];
    st[so + S_LIFT_V] = n >= 2 ? L[n - 1] - L[n - 2] : (has ? L[n - 1] - st[si + S_LIFT] : 0);
    rep.groundLiftCm = L[n - 1] * 100;

    // 3. feet
    for (let q = 0; q < 2 * FOOT_REC; q++) st[so + S_FOOT + q] = has ? st[si + S_FOOT + q] : 0;
    const T3 = this.target;
    if (opt.feet) {
      for (let i = 0; i < n; i++) {
        const fo = i * FRAME_DIM;
        forwardKinematics(this.skel, W, fo, G, P);
        let locked = false;
        for (let side = 0; side < 2; side++) {
          const b = so + S_FOOT + FOOT_REC * side, a3 = 3 * (7 + side);
          const ax = P[a3], ay = P[a3 + 1], az = P[a3 + 2];
          const tzs = Math.max(az, this.sole[side]); // sole[side]: the ankle's height with its sole on z = 0
          if (st[b + 4] > 0) { // stepping: from the old pin toward the generated ankle, lifted
            stepTarget(st, b, ax, ay, tzs, T3);
            rep.footLockCm = Math.max(rep.footLockCm, 100 * Math.hypot(T3[0] - ax, T3[1] - ay, T3[2] - az));
            solveLegIK(W, fo, side as 0 | 1, G, P, T3[0], T3[1], T3[2]);
            continue;
          }
          const prev = st[b] === 1;
          const c = nextContact(prev, az - this.sole[side], V[i * 4 + side]);
          if (c && prev) {
            const d = Math.hypot(st[b + 2] - ax, st[b + 3] - ay);
            if (d > LOCK_LEASH) { st[b + 2] = ax + (LOCK_LEASH / d) * (st[b + 2] - ax); st[b + 3] = ay + (LOCK_LEASH / d) * (st[b + 3] - ay); }
          }
          let w = st[b + 1];
          if (c && !prev) {
            // the pin starts where the foot is shown now (continuous when a blend-out is still running)
            const sw = smooth(w);
            st[b + 2] = ax + sw * (st[b + 2] - ax);
            st[b + 3] = ay + sw * (st[b + 3] - ay);
          }
          w = c ? Math.min(1, w + 1 / FOOT_BLEND_IN) : Math.max(0, w - 1 / FOOT_BLEND_OUT);
          st[b] = c ? 1 : 0;
          st[b + 1] = w;
          if (STEP_FRAMES > 0 && c && w >= 1 && st[so + S_FOOT + FOOT_REC * (1 - side) + 4] === 0 && reachExcess(P, side, st[b + 2], st[b + 3], tzs) > 0) {
            // out of reach, and the other foot is not stepping: a step starts on this frame
            st[b + 4] = STEP_FRAMES; st[b + 5] = st[b + 2]; st[b + 6] = st[b + 3];
            stepTarget(st, b, ax, ay, tzs, T3);
            rep.footLockCm = Math.max(rep.footLockCm, 100 * Math.hypot(T3[0] - ax, T3[1] - ay, T3[2] - az));
            solveLegIK(W, fo, side as 0 | 1, G, P, T3[0], T3[1], T3[2]);
            rep.footSteps++;
            continue;
          }
          if (w > 0) {
            reachPin(st, b + 2, P, side, tzs);
            const sw = smooth(w);
            const tx = ax + sw * (st[b + 2] - ax), ty = ay + sw * (st[b + 3] - ay);
            const tz = az + sw * (tzs - az);
            rep.footLockCm = Math.max(rep.footLockCm, 100 * Math.hypot(tx - ax, ty - ay, tz - az));
            solveLegIK(W, fo, side as 0 | 1, G, P, tx, ty, tz);
            if (c) locked = true;
          }
        }
        if (locked) rep.lockedFrames++;
      }
    }
    st[so + S_HAS] = 1;
    for (let i = 0; i < n * FRAME_DIM; i++) out[s * FRAME_DIM + i] = W[i];
    return rep;
  }
}

/** Mean over the 52 joints of |b - a| (positions, 52 * 3). */
function meanMove(a: Float64Array, b: Float64Array): number {
  let sum = 0;
  for (let j = 0; j < 3 * NUM_JOINTS; j += 3) sum += Math.hypot(b[j] - a[j], b[j + 1] - a[j + 1], b[j + 2] - a[j + 2]);
  return sum / NUM_JOINTS;
}

function stepEnd(steps: readonly FinishStep[], k: number, T: number): number {
  return k + 1 < steps.length ? steps[k + 1].start : T;
}

/** Throws unless the steps tile [0, T): start 0, increasing, last start < T. */
export function checkSteps(steps: readonly FinishStep[], T: number): void {
  if (steps.length === 0) {
    if (T !== 0) throw new Error(`finish: ${T} frames but no steps`);
    return;
  }
  if (steps[0].start !== 0) throw new Error(`finish: the first step starts at frame ${steps[0].start}, expected 0`);
  for (let k = 0; k < steps.length; k++) {
    const { start, transLen } = steps[k];
    const end = stepEnd(steps, k, T);
    if (!Number.isInteger(start) || !(end > start)) throw new Error(`finish: step ${k} spans frames [${start}, ${end}) of ${T}`);
    if (!(Number.isFinite(transLen) && transLen >= 0)) throw new Error(`finish: step ${k} has transition length ${transLen}`);
  }
}

/** Step boundaries of assembled step results ([T_0, S_0, T_1, S_1, ...], multiact.assemble). */
export function stepsOf(results: readonly { transLen: number; currLen: number }[]): FinishStep[] {
  const out: FinishStep[] = [];
  let start = 0;
  for (const r of results) {
    out.push({ start, transLen: r.transLen });
    start += r.transLen + r.currLen;
  }
  return out;
}

/** One-call finishing: a new finished buffer (or `out`) and the per-step reports. */
export function finishMotion(
  frames: Float32Array, body: FinishBody, steps: readonly FinishStep[], options: FinishOptions, out?: Float32Array,
): { frames: Float32Array; reports: StepFinishReport[] } {
  const res = out ?? new Float32Array(frames.length);
  const reports = new MotionFinisher(body).finish(frames, steps, options, res, 0);
  return { frames: res, reports };
}
