import { describe, expect, it } from 'vitest';
import { FRAME_DIM, TRANS_OFFSET } from '../../../src/core/frame';
import { decayAt, seamFrames, writeDecay, DECAY_SIZE } from '../../../src/core/finish/inertialize';
import { forwardKinematics } from '../../../src/core/kinematics';
import { solveLegIK } from '../../../src/core/finish/twoBoneIK';
import { STEP_LIFT } from '../../../src/core/finish/contacts';
import { MotionFinisher, finishMotion, stepsOf, type FinishStep } from '../../../src/core/finish/finishMotion';
import { FINISH_BODY, SKEL, joints, lowestSole, motion, pose, rootZ, standingHeight } from './finishMotions';

const ALL = { seams: true, ground: true, feet: true };
const SEAMS = { seams: true, ground: false, feet: false };

describe('quintic decay (Bollo)', () => {
  it('starts at x0 with rate v0 and is exactly 0 from t1 on', () => {
    const d = new Float64Array(DECAY_SIZE);
    writeDecay(0.05, -0.004, 10, d);
    expect(decayAt(d, 0, 0)).toBeCloseTo(0.05, 12);
    const h = 1e-6;
    expect((decayAt(d, 0, h) - decayAt(d, 0, 0)) / h).toBeCloseTo(-0.004, 5);
    const t1 = d[3];
    expect(t1).toBeLessThanOrEqual(10);
    expect(Math.abs(decayAt(d, 0, t1 - 1e-6))).toBeLessThan(1e-9);
    for (const t of [t1, t1 + 1, 50]) expect(decayAt(d, 0, t)).toBe(0);
  });

  it('from rest it is the smooth quintic step, monotonic', () => {
    const d = new Float64Array(DECAY_SIZE);
    writeDecay(1, 0, 10, d);
    let last = 1;
    for (let t = 0; t <= 10; t += 0.5) {
      const x = decayAt(d, 0, t);
      const u = t / 10;
      expect(x).toBeCloseTo(1 - 10 * u ** 3 + 15 * u ** 4 - 6 * u ** 5, 12);
      expect(x).toBeLessThanOrEqual(last + 1e-15);
      last = x;
    }
  });

  it('N follows the transition length within [6, 20] frames and the step', () => {
    expect(seamFrames(9, 60)).toBe(9);
    expect(seamFrames(0, 60)).toBe(6);
    expect(seamFrames(40, 60)).toBe(20);
    expect(seamFrames(9, 5)).toBe(4);
  });
});

describe('two-bone leg IK', () => {
  it('reaches a reachable target, keeps bone lengths and the foot orientation', () => {
    const p = pose(0.3);
    const f = motion(1, () => p, () => [0.1, -0.2, standingHeight(p)]);
    const G = new Float64Array(52 * 9), P = new Float64Array(52 * 3);
    forwardKinematics(SKEL, f, 0, G, P);
    const before = { G: G.slice(), P: P.slice() };
    const t = [P[21] + 0.04, P[22] - 0.03, P[23] + 0.02]; // left ankle (7) moved 5.4 cm
    const left = solveLegIK(f, 0, 0, G, P, t[0], t[1], t[2]);
    expect(left).toBe(0);
    forwardKinematics(SKEL, f, 0, G, P);
    for (let c = 0; c < 3; c++) expect(P[21 + c]).toBeCloseTo(t[c], 5);
    const len = (Q: Float64Array, a: number, b: number) => Math.hypot(Q[3 * a] - Q[3 * b], Q[3 * a + 1] - Q[3 * b + 1], Q[3 * a + 2] - Q[3 * b + 2]);
    expect(len(P, 1, 4)).toBeCloseTo(len(before.P, 1, 4), 5);
    expect(len(P, 4, 7)).toBeCloseTo(len(before.P, 4, 7), 5);
    for (let i = 0; i < 9; i++) expect(G[63 + i]).toBeCloseTo(before.G[63 + i], 5); // ankle world rotation kept
    for (let i = 0; i < 9; i++) expect(G[90 + i]).toBeCloseTo(before.G[90 + i], 5); // toes follow
    // the knee still bends forward (world -Y is the body's front here)
    expect(P[13]).toBeLessThan(P[4] - 0.01);
    // the other leg is untouched
    for (let c = 0; c < 3; c++) expect(P[24 + c]).toBeCloseTo(before.P[24 + c], 12);
  });

  it('an unreachable target stretches the leg toward it and reports what is left', () => {
    const p = pose(0.2);
    const f = motion(1, () => p, () => [0, 0, standingHeight(p)]);
    const G = new Float64Array(52 * 9), P = new Float64Array(52 * 3);
    forwardKinematics(SKEL, f, 0, G, P);
    const left = solveLegIK(f, 0, 1, G, P, P[24], P[25], P[26] - 0.3);
    expect(left).toBeGreaterThan(0.2);
    expect(Number.isFinite(f[6 * 5])).toBe(true);
  });
});

describe('finishMotion on constructed motions', () => {
  const stand = pose(0);
  const h = standingHeight(stand);

  it('a 5 cm pop becomes a smooth offset that is gone after N frames', () => {
    const T = 40;
    const raw = motion(T, () => stand, (t) => [t < 20 ? 0 : 0.05, 0, h]);
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 20, transLen: 10 }];
    const N = seamFrames(10, 20);
    const { frames, reports } = finishMotion(raw, FINISH_BODY, steps, SEAMS);
    const x = (t: number) => frames[t * FRAME_DIM + TRANS_OFFSET];
    expect(x(19)).toBe(0);
    expect(Math.abs(x(20))).toBeLessThan(1e-7); // the seam frame continues the previous motion (at rest)
    let last = 0;
    for (let t = 20; t < 20 + N; t++) {
      expect(x(t)).toBeGreaterThanOrEqual(last - 1e-7);
      expect(x(t + 1) - x(t)).toBeLessThan(0.05 / N * 1.9); // no step larger than the smooth quintic's peak rate
      last = x(t);
    }
    for (let t = 20 + N; t < T; t++) expect(frames.subarray(t * FRAME_DIM, (t + 1) * FRAME_DIM)).toEqual(raw.subarray(t * FRAME_DIM, (t + 1) * FRAME_DIM));
    expect(reports[1].seamCm).toBeCloseTo(5, 3);
    expect(reports[0].seamCm).toBe(0);
  });

  it('the first generated frames (the postprocessor glitch) are replaced by the settled frame moved back', () => {
    const T = 40;
    const glitch = [0.2, -0.1, 0.08];
    const raw = motion(T, () => stand, (t) => [t < 20 ? 0 : t < 23 ? glitch[t - 20] : 0.05 + 0.001 * (t - 23), 0, h]);
    const { frames } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }, { start: 20, transLen: 10 }], SEAMS);
    const x = (t: number) => frames[t * FRAME_DIM + TRANS_OFFSET];
    for (let t = 20; t < 30; t++) {
      expect(x(t)).toBeGreaterThanOrEqual(x(t - 1) - 1e-7);
      expect(x(t) - x(t - 1)).toBeLessThan(0.012);
    }
    expect(x(30)).toBeCloseTo(0.057, 6);
  });

  it('a rotation pop at the seam decays through the shortest arc', () => {
    const T = 30;
    const turned = pose(0); turned[3 * 16 + 2] = -0.4; // left shoulder
    const raw = motion(T, (t) => (t < 15 ? stand : turned), () => [0, 0, h]);
    const { frames } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }, { start: 15, transLen: 8 }], SEAMS);
    const pos = joints(frames), rawPos = joints(raw);
    const wrist = (P: Float32Array, t: number) => [P[t * 156 + 60], P[t * 156 + 61], P[t * 156 + 62]];
    const d = (a: number[], b: number[]) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    expect(d(wrist(pos, 15), wrist(pos, 14))).toBeLessThan(1e-6);
    let maxStep = 0;
    for (let t = 15; t < 23; t++) maxStep = Math.max(maxStep, d(wrist(pos, t + 1), wrist(pos, t)));
    const pop = d(wrist(rawPos, 15), wrist(rawPos, 14));
    expect(pop).toBeGreaterThan(0.1);
    expect(maxStep).toBeLessThan(pop / 8 * 1.9);
    expect(d(wrist(pos, 23), wrist(rawPos, 23))).toBeLessThan(1e-6);
  });

  it('a sliding planted foot stops sliding', () => {
    const bent = pose(0.35);
    const hb = standingHeight(bent);
    const T = 40;
    // the whole body drifts 0.25 cm per frame (5 cm/s): both planted feet slide 10 cm in all
    const raw = motion(T, () => bent, (t) => [0.0025 * t, 0, hb]);
    const { frames, reports } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }], ALL);
    const pos = joints(frames), rawPos = joints(raw);
    for (const a of [7, 8]) {
      const x0 = pos[3 * a], y0 = pos[3 * a + 1];
      let drift = 0;
      for (let t = 0; t < T; t++) drift = Math.max(drift, Math.hypot(pos[t * 156 + 3 * a] - x0, pos[t * 156 + 3 * a + 1] - y0));
      expect(drift).toBeLessThan(0.002);
      expect(rawPos[(T - 1) * 156 + 3 * a] - rawPos[3 * a]).toBeCloseTo(0.0975, 3);
    }
    // the pelvis still moves as generated
    expect(pos[(T - 1) * 156] - pos[0]).toBeCloseTo(0.0975, 4);
    expect(reports[0].lockedFrames).toBe(T);
    expect(reports[0].footLockCm).toBeGreaterThan(9);
  });

  it('a foot planted while the whole body skates at 0.4 m/s (ACTOR\'s first step) stops sliding', () => {
    const bent = pose(0.35);
    const hb = standingHeight(bent);
    const T = 12;
    // 2 cm per frame: the fastest planted-foot slide of ACTOR's first steps; the old 0.25 m/s contact
    // threshold never locked it
    const raw = motion(T, () => bent, (t) => [0.02 * t, 0, hb]);
    const { frames, reports } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }], ALL);
    const pos = joints(frames);
    for (const a of [7, 8]) {
      let drift = 0;
      for (let t = 0; t < T; t++) drift = Math.max(drift, Math.hypot(pos[t * 156 + 3 * a] - pos[3 * a], pos[t * 156 + 3 * a + 1] - pos[3 * a + 1]));
      expect(drift).toBeLessThan(0.002);
    }
    expect(pos[(T - 1) * 156] - pos[0]).toBeCloseTo(0.22, 4); // the pelvis moves as generated
    expect(reports[0].lockedFrames).toBe(T);
    expect(reports[0].footLockCm).toBeGreaterThan(21);
  });

  it('a pin out of the leg\'s reach makes the feet step in turn instead of sliding', () => {
    // nearly straight legs gliding at 0.3 m/s (ACTOR's gliding walk): a pin held where the contact began
    // is out of reach after a few frames; a pin dragged along slides on the floor at the body's speed
    const straight = pose(0.1);
    const hs = standingHeight(straight);
    const T = 40;
    const raw = motion(T, () => straight, (t) => [0.015 * t, 0, hs]);
    const { frames, reports } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }], ALL);
    const pos = joints(frames);
    const sole = (t: number, a: number) => pos[t * 156 + 3 * a + 2] - (SKEL.restJoints[3 * a + 1] - FINISH_BODY.soleY);
    const a = 3 * 7;
    expect(Math.hypot(pos[3 * 156 + a] - pos[a], pos[3 * 156 + a + 1] - pos[a + 1])).toBeLessThan(0.002); // pinned while in reach
    const up = [0, 0];
    let onSpeed = 0, onCount = 0, maxLift = 0;
    for (let t = 0; t < T; t++) {
      expect(Math.abs(lowestSole(pos, t))).toBeLessThan(0.002); // a foot on the floor in every frame
      const l = sole(t, 7), r = sole(t, 8);
      expect(l > 0.01 && r > 0.01).toBe(false); // never both feet up
      if (l > 0.01) up[0]++;
      if (r > 0.01) up[1]++;
      maxLift = Math.max(maxLift, l, r);
      for (const j of [7, 8]) {
        if (t + 1 < T && sole(t, j) < 0.005) {
          onSpeed += 20 * Math.hypot(pos[(t + 1) * 156 + 3 * j] - pos[t * 156 + 3 * j], pos[(t + 1) * 156 + 3 * j + 1] - pos[t * 156 + 3 * j + 1]);
          onCount++;
        }
      }
    }
    expect(up[0]).toBeGreaterThan(0); // both feet step
    expect(up[1]).toBeGreaterThan(0);
    expect(maxLift).toBeLessThanOrEqual(STEP_LIFT + 1e-3);
    expect(onSpeed / onCount).toBeLessThan(0.1); // on the floor the feet (nearly) stand still
    expect(pos[(T - 1) * 156 + a] - pos[a]).toBeGreaterThan(0.3); // and they travel with the body
    expect(reports[0].footSteps).toBeGreaterThanOrEqual(4);
  });

  it('an already continuous seam (an interpolated stop after a walk) is left alone', () => {
    const T = 40;
    // 6 cm per frame until the seam, then an interpolation that slows to 1 cm per frame: the seam
    // moves less than the motion before it. Inertializing it would carry the 6 cm/frame on (a 3 cm
    // seam jump, then back); it stays as generated, bit for bit.
    const x = (t: number) => (t < 20 ? 0.06 * t : 0.06 * 19 + 0.01 * (t - 19));
    const raw = motion(T, () => stand, (t) => [x(t), 0, h]);
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 20, transLen: 10 }];
    const { frames, reports } = finishMotion(raw, FINISH_BODY, steps, SEAMS);
    expect(frames).toEqual(raw);
    expect(reports[1].seamCm).toBe(0);
    // the same stop with a 10 cm pop at the seam (more than 1.2 x the 6 cm before) is smoothed
    const popped = motion(T, () => stand, (t) => [x(t) + (t < 20 ? 0 : 0.1), 0, h]);
    const p = finishMotion(popped, FINISH_BODY, steps, SEAMS);
    expect(p.reports[1].seamCm).toBeGreaterThan(5);
    const px = (t: number) => p.frames[t * FRAME_DIM + TRANS_OFFSET];
    expect(px(20) - px(19)).toBeLessThan(0.07);
  });

  it('a seam that pops about as far as the motion before it moves, then freezes, is smoothed', () => {
    const T = 40;
    // 2 cm per frame until the seam, a 2 cm pop at it, then still (MACVAE's pop and freeze): each raw
    // frame s .. s+K moves at most 1x the step before, which the rule's former 1.2 left alone.
    const x = (t: number) => (t < 20 ? 0.02 * t : 0.02 * 20);
    const raw = motion(T, () => stand, (t) => [x(t), 0, h]);
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 20, transLen: 10 }];
    const { frames, reports } = finishMotion(raw, FINISH_BODY, steps, SEAMS);
    expect(reports[1].seamCm).toBeGreaterThan(0);
    const px = (t: number) => frames[t * FRAME_DIM + TRANS_OFFSET];
    // frame 20 is where the motion was heading: half-way between the old 2 cm/frame and the new 0
    expect(px(20) - px(19)).toBeCloseTo(0.01, 6);
    // and it comes to rest without a step back or a second pop
    for (let t = 20; t < T - 1; t++) {
      expect(px(t + 1) - px(t)).toBeGreaterThanOrEqual(-1e-6);
      expect(px(t + 1) - px(t)).toBeLessThanOrEqual(0.0201);
    }
    expect(px(T - 1)).toBeCloseTo(0.4, 6);
  });

  it('a body 5 cm under the floor is lifted onto it, smoothly across steps', () => {
    const T = 60;
    // step 0 5 cm under, step 1 7 cm under (drift of the recurrence)
    const raw = motion(T, () => stand, (t) => [0, 0, h - (t < 30 ? 0.05 : 0.07)]);
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 30, transLen: 9 }];
    const { frames, reports } = finishMotion(raw, FINISH_BODY, steps, { seams: false, ground: true, feet: false });
    const pos = joints(frames);
    for (let t = 0; t < 30; t++) expect(lowestSole(pos, t)).toBeCloseTo(0, 5);
    for (let t = 30 + 9; t < T; t++) expect(lowestSole(pos, t)).toBeCloseTo(0, 5);
    expect(reports[0].groundLiftCm).toBeCloseTo(5, 4);
    expect(reports[1].groundLiftCm).toBeCloseTo(7, 4);
    // the lift itself never jumps: at most the smooth quintic's peak rate, 1.875 x 2 cm / 9 frames
    let lift = 0;
    for (let t = 1; t < T; t++) lift = Math.max(lift, Math.abs(rootZ(frames, t) - rootZ(raw, t) - rootZ(frames, t - 1) + rootZ(raw, t - 1)));
    expect(lift).toBeLessThan(0.0045);
    // with every stage on, the body stands on the floor and the 2 cm drop at the seam is gone
    const allFrames = finishMotion(raw, FINISH_BODY, steps, ALL).frames;
    const all = joints(allFrames);
    for (let t = 0; t < T; t++) expect(lowestSole(all, t)).toBeGreaterThan(-1e-4);
    let jump = 0;
    for (let t = 1; t < T; t++) jump = Math.max(jump, Math.abs(rootZ(allFrames, t) - rootZ(allFrames, t - 1)));
    expect(jump).toBeLessThan(1e-4); // the raw step had 2 cm
  });

  it('a jump (both feet off the floor) is left in the air', () => {
    const T = 50;
    const z = (t: number) => (t >= 15 && t < 30 ? 0.3 * Math.sin((Math.PI * (t - 14)) / 16) : 0);
    const raw = motion(T, () => stand, (t) => [0, 0, h + z(t)]);
    // a step that takes off, one whose first 10 frames are in the air and lands, one standing
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 20, transLen: 6 }, { start: 35, transLen: 6 }];
    // ground and feet leave the heights exactly as generated
    const gf = finishMotion(raw, FINISH_BODY, steps, { seams: false, ground: true, feet: true });
    for (let t = 0; t < T; t++) expect(rootZ(gf.frames, t)).toBeCloseTo(rootZ(raw, t), 6);
    // with seams too, the seam in mid-air only smooths the flight (its settle frames follow the
    // generated velocity, not the curve): still up in the air
    const { frames, reports } = finishMotion(raw, FINISH_BODY, steps, ALL);
    const pos = joints(frames);
    for (let t = 0; t < T; t++) expect(Math.abs(rootZ(frames, t) - rootZ(raw, t))).toBeLessThan(0.025);
    for (let t = 15; t < 30; t++) expect(lowestSole(pos, t)).toBeGreaterThan(0.05);
    for (const r of reports) expect(r.groundLiftCm).toBeCloseTo(0, 5);
    // a step entirely in the air keeps the ground it had: nothing pulls it down
    const air = motion(30, () => stand, (t) => [0, 0, h + (t < 15 ? 0 : 0.3)]);
    const a = finishMotion(air, FINISH_BODY, [{ start: 0, transLen: 0 }, { start: 15, transLen: 0 }], { seams: false, ground: true, feet: true });
    expect(a.reports[1].plantedFrames).toBe(0);
    expect(a.reports[1].lockedFrames).toBe(0);
    for (let t = 15; t < 30; t++) expect(rootZ(a.frames, t)).toBeCloseTo(h + 0.3, 5);
  });

  it('finishing incrementally as steps arrive equals finishing the whole motion', () => {
    const bent = pose(0.2);
    const hb = standingHeight(bent);
    const T = 90;
    const raw = motion(T, (t) => { const p = pose(0.2 + 0.1 * Math.sin(t / 7)); p[3 * 16 + 2] = t < 30 ? 0 : t < 60 ? -0.3 : 0.2; return p; },
      (t) => [0.003 * t + (t >= 30 ? 0.02 : 0), 0.01 * Math.sin(t / 5), hb - 0.001 * Math.floor(t / 30) - 0.02]);
    const steps: FinishStep[] = [{ start: 0, transLen: 0 }, { start: 30, transLen: 9 }, { start: 60, transLen: 12 }];
    const whole = finishMotion(raw, FINISH_BODY, steps, ALL);
    const f = new MotionFinisher(FINISH_BODY);
    const out = new Float32Array(raw.length);
    let reps = f.finish(raw.subarray(0, 30 * FRAME_DIM), steps.slice(0, 1), ALL, out, 0);
    reps = f.finish(raw.subarray(0, 60 * FRAME_DIM), steps.slice(0, 2), ALL, out, 1);
    reps = f.finish(raw, steps, ALL, out, 2);
    expect(out).toEqual(whole.frames);
    expect(reps).toEqual(whole.reports);
    // re-finishing from a step it no longer has (options changed) starts over
    f.finish(raw, steps, SEAMS, out, 2);
    expect(out).toEqual(finishMotion(raw, FINISH_BODY, steps, SEAMS).frames);
  });

  it('with every stage off the frames pass through bit for bit; stepsOf reads step results', () => {
    const raw = motion(20, () => pose(0.1), (t) => [0.01 * t, 0, 0.5]);
    const { frames } = finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }, { start: 10, transLen: 4 }], { seams: false, ground: false, feet: false });
    expect(frames).toEqual(raw);
    expect(stepsOf([{ transLen: 0, currLen: 30 }, { transLen: 9, currLen: 50 }])).toEqual([{ start: 0, transLen: 0 }, { start: 30, transLen: 9 }]);
    expect(() => finishMotion(raw, FINISH_BODY, [{ start: 1, transLen: 0 }], ALL)).toThrow(/first step starts at frame 1/);
    expect(() => finishMotion(raw, FINISH_BODY, [{ start: 0, transLen: 0 }, { start: 25, transLen: 0 }], ALL)).toThrow(/step 1 spans frames \[25, 20\)/);
  });
});
