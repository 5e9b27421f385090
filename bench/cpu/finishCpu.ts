/**
 * Motion finishing (src/core/finish) on real generated motion: its CPU time per frame, and the
 * quality figures it is for (seams, ground, foot skate), finishing on vs off. No Node APIs: built
 * for Node (vite build --ssr) and for the bench page (vite build, ES module) by bench/finish.mjs.
 *
 * - finishCpu: microseconds per frame of MotionFinisher.finish over a whole motion (every stage, and
 *   each stage alone), median of `passes` after two warm-up passes of every combination.
 * - generate: a MultiAct timeline of `labels` through any StepRunner (the app's own loop, core/multiact).
 * - quality: per step on the shown frames, with these definitions (joints = the 22 body joints,
 *   foot joints = ankles 7/8 and balls 10/11):
 *     seam_jump_cm      mean joint displacement from the last frame of step k-1 to the first of k
 *     in_clip_cm        mean joint displacement per frame inside the step's action
 *     lowest_foot_cm    mean over the step's action frames of the lowest foot joint's z
 *                       (the evaluation's foot_height; real test: 0.657 cm, reports/eval.json)
 *     penetration_cm    mean over those frames of how far that joint is below z = 0
 *     skate_cm_s        mean horizontal speed of foot joints over their planted frames in the action
 *                       (export/data/retarget.py planted_slide: within 3 cm of the joint's 5th
 *                       percentile height, slower than 0.5 m/s; real corpus mean 5.18 cm/s)
 *     action_dev_cm     mean root-relative joint position change finishing made in the action
 */
import { parseBodyAsset } from '../../src/core/bodyAsset';
import { FRAME_DIM } from '../../src/core/frame';
import { motionJointPositions } from '../../src/core/kinematics';
import { MotionFinisher, finishBodyOf, stepsOf, type FinishStep, type StepFinishReport } from '../../src/core/finish/finishMotion';
import type { FinishOptions } from '../../src/core/finish/options';
import { parseManifest } from '../../src/core/manifest';
import { MultiActLoop, assemble, type StepResult, type StepRunner } from '../../src/core/multiact';
import { applyEdit, emptyTimeline, newSegment } from '../../src/core/timeline';

type Stats = { median: number; min: number; max: number };

function stats(xs: number[]): Stats {
  const s = [...xs].sort((a, b) => a - b);
  return { median: s[s.length >> 1], min: s[0], max: s[s.length - 1] };
}

const OPTIONS: Record<string, FinishOptions> = {
  all: { seams: true, ground: true, feet: true },
  seams: { seams: true, ground: false, feet: false },
  ground: { seams: false, ground: true, feet: false },
  feet: { seams: false, ground: false, feet: true },
};

export interface FinishCpu {
  frames: number; steps: number; passes: number; us_per_frame: Record<string, Stats>; incremental_last_step_ms: number;
  /** Process CPU time (user + system) per frame, when a CPU clock was given (less sensitive to a loaded machine). */
  cpu_us_per_frame: Record<string, Stats> | null;
}

/** cpuNow: the process' CPU time in ms (Node: process.cpuUsage), or null where there is none (a page). */
export function finishCpu(bodyBytes: Uint8Array, frames: Float32Array, steps: FinishStep[], passes = 9, now = () => performance.now(),
  cpuNow: (() => number) | null = null): FinishCpu {
  const fb = finishBodyOf(parseBodyAsset(bodyBytes));
  const T = frames.length / FRAME_DIM;
  const out = new Float32Array(frames.length);
  const us: Record<string, Stats> = {};
  const cpu: Record<string, Stats> = {};
  // warm-up: every stage combination twice first, so the JIT has compiled all of it before timing
  for (let w = 0; w < 2; w++) for (const opt of Object.values(OPTIONS)) new MotionFinisher(fb).finish(frames, steps, opt, out, 0);
  for (const [name, opt] of Object.entries(OPTIONS)) {
    const f = new MotionFinisher(fb);
    f.finish(frames, steps, opt, out, 0); // (buffer allocation)
    const per: number[] = [], perCpu: number[] = [];
    for (let p = 0; p < passes; p++) {
      const c0 = cpuNow ? cpuNow() : 0;
      const t0 = now();
      f.finish(frames, steps, opt, out, 0);
      per.push(((now() - t0) * 1e3) / T);
      if (cpuNow) perCpu.push(((cpuNow() - c0) * 1e3) / T);
    }
    us[name] = stats(per);
    if (cpuNow) cpu[name] = stats(perCpu);
  }
  // what the page does when a step arrives: finish only that step
  const f = new MotionFinisher(fb);
  f.finish(frames, steps, OPTIONS.all, out, 0);
  const last: number[] = [];
  for (let p = 0; p < passes; p++) {
    const t0 = now();
    f.finish(frames, steps, OPTIONS.all, out, steps.length - 1);
    last.push(now() - t0);
  }
  return { frames: T, steps: steps.length, passes, us_per_frame: us, incremental_last_step_ms: stats(last).median, cpu_us_per_frame: cpuNow ? cpu : null };
}

/** Generates `labels` (one chip each, seeds given) with the app's loop on `runner`. */
export async function generate(runner: StepRunner, manifestText: string, labels: string[], seeds: number[]): Promise<{ frames: Float32Array; steps: FinishStep[]; results: StepResult[] }> {
  const m = parseManifest(manifestText);
  let t = emptyTimeline(m.id);
  labels.forEach((l, i) => { t = applyEdit(t, { kind: 'insert', index: i, segment: newSegment(t, m, l, seeds[i]) }).timeline; });
  let loop: MultiActLoop | null = null;
  await new Promise<void>((resolve, reject) => {
    loop = new MultiActLoop(runner, m, {
      idle: () => resolve(),
      state: (_id, s, err) => { if (s === 'error') reject(new Error(err?.message)); },
    });
    loop.setTimeline(t);
  });
  const results = (loop as unknown as MultiActLoop).results();
  return { frames: assemble(results), steps: stepsOf(results), results };
}

export interface StepQuality {
  seam_jump_cm: number; in_clip_cm: number; lowest_foot_cm: number; penetration_cm: number; skate_cm_s: number; action_dev_cm: number;
}

const BODY22 = Array.from({ length: 22 }, (_, j) => j);
const FEET = [7, 8, 10, 11];

function pct(xs: number[], q: number): number {
  const s = [...xs].sort((a, b) => a - b);
  const i = (s.length - 1) * q, lo = Math.floor(i), hi = Math.ceil(i);
  return s[lo] + (s[hi] - s[lo]) * (i - lo);
}

/** Per-step quality figures of shown frames (and of the raw ones, for action_dev_cm). */
export function quality(bodyBytes: Uint8Array, shown: Float32Array, raw: Float32Array, steps: FinishStep[], results: { transLen: number; currLen: number }[], fps = 20): StepQuality[] {
  const body = parseBodyAsset(bodyBytes);
  const skel = { parents: body.parents, restJoints: body.restJoints };
  const P = motionJointPositions(skel, shown), R = motionJointPositions(skel, raw);
  const at = (A: Float32Array, t: number, j: number, c: number) => A[t * 156 + 3 * j + c];
  const disp = (t: number) => {
    let s = 0;
    for (const j of BODY22) s += Math.hypot(at(P, t, j, 0) - at(P, t - 1, j, 0), at(P, t, j, 1) - at(P, t - 1, j, 1), at(P, t, j, 2) - at(P, t - 1, j, 2));
    return (100 * s) / BODY22.length;
  };
  return steps.map((st, k) => {
    const a0 = st.start + results[k].transLen, a1 = a0 + results[k].currLen;
    let inClip = 0;
    for (let t = a0 + 1; t < a1; t++) inClip += disp(t);
    let low = 0, pen = 0, dev = 0;
    for (let t = a0; t < a1; t++) {
      let m = Infinity;
      for (const j of FEET) m = Math.min(m, at(P, t, j, 2));
      low += m; pen += Math.max(0, -m);
      let d = 0;
      for (const j of BODY22) {
        d += Math.hypot(
          at(P, t, j, 0) - at(P, t, 0, 0) - at(R, t, j, 0) + at(R, t, 0, 0),
          at(P, t, j, 1) - at(P, t, 0, 1) - at(R, t, j, 1) + at(R, t, 0, 1),
          at(P, t, j, 2) - at(P, t, 0, 2) - at(R, t, j, 2) + at(R, t, 0, 2));
      }
      dev += d / BODY22.length;
    }
    const n = a1 - a0;
    // planted slide (export/data/retarget.py planted_slide) over the action frames
    let slide = 0, planted = 0;
    for (const j of FEET) {
      const z: number[] = [];
      for (let t = a0; t < a1; t++) z.push(at(P, t, j, 2));
      const floor = pct(z, 0.05);
      for (let t = a0; t < a1; t++) {
        const tp = Math.max(a0, t - 1), tn = Math.min(a1 - 1, t + 1);
        const v = (Math.hypot(at(P, tn, j, 0) - at(P, tp, j, 0), at(P, tn, j, 1) - at(P, tp, j, 1)) / (tn - tp)) * fps;
        if (z[t - a0] - floor < 0.03 && v < 0.5) { slide += v; planted++; }
      }
    }
    return {
      seam_jump_cm: k === 0 ? NaN : disp(st.start), in_clip_cm: inClip / Math.max(1, n - 1),
      lowest_foot_cm: (100 * low) / n, penetration_cm: (100 * pen) / n,
      skate_cm_s: planted ? (100 * slide) / planted : 0, action_dev_cm: (100 * dev) / n,
    };
  });
}

/** Finishes frames with every stage on; the reports too. */
export function finishAll(bodyBytes: Uint8Array, frames: Float32Array, steps: FinishStep[]): { frames: Float32Array; reports: StepFinishReport[] } {
  const fb = finishBodyOf(parseBodyAsset(bodyBytes));
  const out = new Float32Array(frames.length);
  const reports = new MotionFinisher(fb).finish(frames, steps, OPTIONS.all, out, 0);
  return { frames: out, reports };
}

export { OrtStepRunner } from '../../src/worker/ortRunner';

/** Joint positions (T*52*3) of frames on the body. */
export function jointPositions(bodyBytes: Uint8Array, frames: Float32Array): Float32Array {
  const body = parseBodyAsset(bodyBytes);
  return motionJointPositions({ parents: body.parents, restJoints: body.restJoints }, frames);
}

/** Finishes with the given stages. */
export function finishWith(bodyBytes: Uint8Array, frames: Float32Array, steps: FinishStep[], opt: FinishOptions): Float32Array {
  const out = new Float32Array(frames.length);
  new MotionFinisher(finishBodyOf(parseBodyAsset(bodyBytes))).finish(frames, steps, opt, out, 0);
  return out;
}
