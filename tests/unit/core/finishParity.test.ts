/**
 * Parity of motion finishing with its Python twin (export/finishing, `python -m export fixtures
 * finish`): the constructed motion of tests/fixtures/finish.json (two seam pops, one continuous seam,
 * sliding feet, a body under the floor) finished with every stage and each stage alone, frames and reports to 1e-5.
 */
import fs from 'node:fs';
import { describe, expect, it } from 'vitest';
import { FRAME_DIM } from '../../../src/core/frame';
import { MotionFinisher, finishMotion, type FinishStep } from '../../../src/core/finish/finishMotion';

const F = 'tests/fixtures/finish.json';

interface Case { options: { seams: boolean; ground: boolean; feet: boolean }; frames: number[][]; reports: Record<string, number>[] }
const d = JSON.parse(fs.readFileSync(F, 'utf8')) as { rest_joints: number[][]; sole_y: number; steps: [number, number][]; frames: number[][]; cases: Record<string, Case> };
const body = { restJoints: Float32Array.from(d.rest_joints.flat()), soleY: d.sole_y };
const frames = Float32Array.from(d.frames.flat());
const steps: FinishStep[] = d.steps.map(([start, transLen]) => ({ start, transLen }));
const KEYS: [string, string][] = [['seam_cm', 'seamCm'], ['ground_lift_cm', 'groundLiftCm'], ['planted_frames', 'plantedFrames'], ['foot_lock_cm', 'footLockCm'], ['locked_frames', 'lockedFrames'], ['foot_steps', 'footSteps']];

describe('finishing parity with Python (tests/fixtures/finish.json)', () => {
  it('holds a constructed motion of 4 steps', () => {
    expect(frames.length).toBe(64 * FRAME_DIM);
    expect(steps.length).toBe(4);
    expect(Object.keys(d.cases).sort()).toEqual(['all', 'feet', 'ground', 'seams']);
  });

  for (const [name, c] of Object.entries(d.cases)) {
    it(`${name}: frames and reports agree to 1e-5`, () => {
      const { frames: out, reports } = finishMotion(frames, body, steps, c.options);
      const want = c.frames.flat();
      let worst = 0, at = -1;
      for (let i = 0; i < want.length; i++) {
        const e = Math.abs(out[i] - want[i]);
        if (e > worst) { worst = e; at = i; }
      }
      expect(worst, `largest difference at frame ${Math.floor(at / FRAME_DIM)}, value ${at % FRAME_DIM}`).toBeLessThan(1e-5);
      expect(reports.length).toBe(c.reports.length);
      reports.forEach((r, k) => {
        for (const [py, ts] of KEYS) expect((r as unknown as Record<string, number>)[ts]).toBeCloseTo(c.reports[k][py], 5);
      });
      // and incrementally, step by step, as the page does
      const f = new MotionFinisher(body);
      const inc = new Float32Array(frames.length);
      for (let k = 0; k < steps.length; k++) {
        const end = k + 1 < steps.length ? steps[k + 1].start : frames.length / FRAME_DIM;
        f.finish(frames.subarray(0, end * FRAME_DIM), steps.slice(0, k + 1), c.options, inc, k);
      }
      expect(Array.from(inc)).toEqual(Array.from(out));
    });
  }
});
