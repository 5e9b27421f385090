/**
 * The converted official-layout model (tests/fixtures/official/, a tiny SYNTHETIC checkpoint with
 * random weights in the real layout, written by `python -m export official fixture`) in
 * onnxruntime-web (WASM, Node):
 * 1. one step against the PyTorch replica's output (tests/fixtures/official_step.json), 1e-4;
 * 2. the TypeScript MultiAct loop from the manifest's neutral pose over its labels (no ACTOR),
 *    with the shapes, finiteness, length limits and root continuity at every seam.
 */
import { describe, expect, it } from 'vitest';
import fs from 'node:fs';
import path from 'node:path';
import * as ort from 'onnxruntime-web';
import { OrtStepRunner, verifyModelBytes } from '../../../src/worker/ortRunner';
import { modelOf, parseManifest } from '../../../src/core/manifest';
import { MultiActLoop, assemble, type MacvaeBatch, type StepResult } from '../../../src/core/multiact';
import { FRAME_DIM } from '../../../src/core/frame';
import { commit, emptyHistory, emptyTimeline, newSegment, type Timeline } from '../../../src/core/timeline';

const ROOT = path.resolve(__dirname, '../../..');
const DIR = path.join(ROOT, 'tests/fixtures/official');
const W = 120;

ort.env.wasm.numThreads = 1;

function flat(v: unknown): number[] {
  return Array.isArray(v) ? v.flatMap(flat) : [v as number];
}

async function load() {
  const m = parseManifest(fs.readFileSync(path.join(DIR, 'manifest.json'), 'utf8'));
  const e = modelOf(m, 'macvae')!;
  const bytes = new Uint8Array(fs.readFileSync(path.join(DIR, e.file)));
  await verifyModelBytes(bytes, e.file, e.bytes, e.sha256);
  const runner = await OrtStepRunner.create(ort, [{ kind: 'macvae', bytes, output: e.outputs[0].name }], {
    executionProviders: ['wasm'], graphOptimizationLevel: 'all',
  });
  return { m, runner };
}

describe('official-layout model (synthetic fixture) in onnxruntime-web', () => {
  it('is a macvae-only, body-null, 53-label bundle with the official length limits', () => {
    const m = parseManifest(fs.readFileSync(path.join(DIR, 'manifest.json'), 'utf8'));
    expect(m.body).toBeNull();
    expect(m.labels.length).toBe(53);
    expect(modelOf(m, 'actor')).toBeUndefined();
    expect(m.styles).toEqual([]);
    const lengths = (modelOf(m, 'macvae')!.config as { lengths: Record<string, number> }).lengths;
    expect(lengths.prev_min).toBe(4);
    expect(lengths.total_max).toBe(120);
  });

  it('reproduces the replica step (official_step.json) within 1e-4', async () => {
    const v = JSON.parse(fs.readFileSync(path.join(ROOT, 'tests/fixtures/official_step.json'), 'utf8'));
    const { m, runner } = await load();
    const inp = v.inputs;
    const D = v.latent as number;
    expect(modelOf(m, 'macvae')!.latent).toBe(D);
    const prev = new Float32Array(W * FRAME_DIM);
    prev.set(flat(inp.prev_frames));
    expect(flat(inp.prev_frames).length).toBe(inp.prev_len * FRAME_DIM);
    const out = await runner.macvae({
      batch: 1, prev, prevLen: [inp.prev_len], transLen: [inp.trans_len], currLen: [inp.curr_len],
      action: [inp.action], style: [inp.style], zP: Float32Array.from(flat(inp.z_p)), zC: Float32Array.from(flat(inp.z_c)),
    });
    expect(out.length).toBe(W * FRAME_DIM);
    const want = flat(v.expected.motion_frames);
    const n = inp.trans_len + inp.curr_len;
    expect(want.length).toBe(n * FRAME_DIM);
    let maxDiff = 0;
    for (let i = 0; i < want.length; i++) maxDiff = Math.max(maxDiff, Math.abs(out[i] - want[i]));
    let tail = 0;
    for (let i = want.length; i < out.length; i++) tail = Math.max(tail, Math.abs(out[i]));
    console.log(`official fixture: max |web - replica| = ${maxDiff.toExponential(2)} over ${n} frames (tolerance ${v.tolerance}); tail max ${tail}`);
    expect(maxDiff).toBeLessThan(1e-4);
    expect(tail).toBe(0);
    // Sanity: the comparison can fail (a different label gives a different motion).
    const other = await runner.macvae({
      batch: 1, prev: (() => { const p = new Float32Array(W * FRAME_DIM); p.set(flat(inp.prev_frames)); return p; })(),
      prevLen: [inp.prev_len], transLen: [inp.trans_len], currLen: [inp.curr_len], action: [(inp.action + 1) % 53],
      style: [0], zP: Float32Array.from(flat(inp.z_p)), zC: Float32Array.from(flat(inp.z_c)),
    });
    let d2 = 0;
    for (let i = 0; i < want.length; i++) d2 = Math.max(d2, Math.abs(other[i] - want[i]));
    expect(d2).toBeGreaterThan(1e-3);
    await runner.release();
  }, 60_000);

  it('runs the recurrent loop from the neutral pose over 6 of its labels', async () => {
    const { m, runner } = await load();
    const calls: { prevLen: number; transLen: number; currLen: number; prev: Float32Array; out?: Float32Array }[] = [];
    const recording = {
      macvae: async (b: MacvaeBatch) => {
        const c = { prevLen: b.prevLen[0], transLen: b.transLen[0], currLen: b.currLen[0], prev: b.prev.slice(0, b.prevLen[0] * FRAME_DIM) } as (typeof calls)[number];
        calls.push(c);
        const out = await runner.macvae(b);
        c.out = out.slice();
        return out;
      },
      actor: () => Promise.reject(new Error('the official bundle has no actor')),
    };
    const picks = [0, 7, 19, 31, 44, 52].map((i) => m.labels[i]);
    let t: Timeline = emptyTimeline(m.id);
    let h = emptyHistory();
    picks.forEach((label, i) => {
      const r = commit(t, h, { kind: 'insert', index: i, segment: newSegment(t, m, label, 1000 + i) });
      t = r.timeline; h = r.history;
    });
    const steps: StepResult[] = [];
    const done = new Promise<void>((resolve, reject) => {
      const loop = new MultiActLoop(recording, m, {
        step: (_i, r) => steps.push(r),
        state: (_id, s, err) => { if (s === 'error') reject(new Error(err?.message)); },
        idle: () => { if (steps.length === picks.length) resolve(); },
      });
      loop.setTimeline(t);
    });
    await done;
    expect(calls.length).toBe(picks.length);
    // Step 0 starts from 4 frames of the neutral pose, canonicalized (anchor at the origin).
    expect(calls[0].prevLen).toBe(4);
    for (let f = 0; f < 4; f++) {
      for (let k = 0; k < 312; k++) expect(calls[0].prev[f * FRAME_DIM + k]).toBeCloseTo(m.neutralPose[k], 5);
    }
    expect(Math.hypot(...calls[0].prev.slice(3 * FRAME_DIM + 312, 4 * FRAME_DIM))).toBeLessThan(1e-6);
    calls.forEach((c, i) => {
      expect(c.prevLen, `step ${i} prev_len`).toBeGreaterThanOrEqual(4);
      expect(c.prevLen + c.transLen + c.currLen, `step ${i} total`).toBeLessThanOrEqual(120);
      expect(c.transLen).toBeLessThanOrEqual(118);
      if (i > 0) expect(c.prevLen).toBe(Math.min(steps[i - 1].currLen, 120 - c.transLen - c.currLen));
    });
    steps.forEach((r, i) => {
      const seg = t.segments[i];
      expect(r.transition.length, `step ${i} transition`).toBe(r.transLen * FRAME_DIM);
      expect(r.action.length, `step ${i} action`).toBe(seg.duration * FRAME_DIM);
      expect(r.transLen).toBe(m.defaultLengths[seg.label].transition > 40 ? 40 : m.defaultLengths[seg.label].transition);
      for (const a of [r.transition, r.action]) for (let k = 0; k < a.length; k++) expect(Number.isFinite(a[k])).toBe(true);
    });
    // Root continuity at each seam: the previous action's last frame is the canonical anchor
    // (x = 0 in the model's frame), and uncanonicalizing is a rotation about the world up axis
    // plus that anchor, so the world jump from the anchor to the first generated frame must equal
    // the model's own canonical offset of that frame (no drift, no mirrored or misplaced seam).
    const all = assemble(steps);
    const n = all.length / FRAME_DIM;
    const root = (f: number) => all.slice(f * FRAME_DIM + 312, f * FRAME_DIM + 315);
    let o = 0;
    const seamJumps: number[] = [];
    for (let i = 0; i < steps.length; i++) {
      const last = i === 0 ? m.neutralPose.slice(312, 315) : root(o - 1);
      const first = root(o);
      const jump = Math.hypot(first[0] - last[0], first[1] - last[1], first[2] - last[2]);
      const c = calls[i].out!;
      const canon = Math.hypot(c[312], c[313], c[314]);
      expect(Math.abs(jump - canon), `seam ${i}: world jump ${jump} vs canonical offset ${canon}`).toBeLessThan(1e-4);
      // Height is kept: the vertical offset is the model's vertical offset (only yaw is removed).
      expect(Math.abs((first[2] - last[2]) - c[314]), `seam ${i} height`).toBeLessThan(1e-4);
      // The previous motion fed to the model ends at its anchor: translation 0.
      const a = calls[i].prev.subarray((calls[i].prevLen - 1) * FRAME_DIM + 312, calls[i].prevLen * FRAME_DIM);
      expect(Math.hypot(a[0], a[1], a[2])).toBeLessThan(1e-6);
      seamJumps.push(jump);
      o += steps[i].transLen + steps[i].currLen;
    }
    expect(o).toBe(n);
    console.log(`official loop: ${n} frames; root jump at seams ${seamJumps.map((x) => x.toFixed(3)).join(', ')} m (= the model's canonical offsets)`);
    await runner.release();
  }, 120_000);
});
