/**
 * A model folder as the page opens it with `?model=<folder>/`: its manifest.json through the page's
 * loader (src/core/manifest.ts), its model files against their sha256 and sizes, and the page's
 * MultiAct loop (no ACTOR: it starts from the neutral pose) over three of its labels in
 * onnxruntime-web (WASM, Node).
 *
 * The folder is MULTIACT_MODEL_DIR when set: export/tests/onnx/test_babel_bundle.py sets it to the
 * folder it bundles from synthetic BABEL + AMASS files. Without it, the converted official-layout
 * fixture (tests/fixtures/official/) is checked the same way.
 */
import { describe, expect, it } from 'vitest';
import fs from 'node:fs';
import path from 'node:path';
import * as ort from 'onnxruntime-web';
import { OrtStepRunner, verifyModelBytes } from '../../../src/worker/ortRunner';
import { modelOf, parseManifest } from '../../../src/core/manifest';
import { MultiActLoop, type StepResult } from '../../../src/core/multiact';
import { FRAME_DIM } from '../../../src/core/frame';
import { commit, emptyHistory, emptyTimeline, newSegment, type Timeline } from '../../../src/core/timeline';

const ROOT = path.resolve(__dirname, '../../..');
const DIR = process.env.MULTIACT_MODEL_DIR ?? path.join(ROOT, 'tests/fixtures/official');
const EXPECT_BODY_NULL = process.env.MULTIACT_EXPECT_BODY_NULL !== '0';

ort.env.wasm.numThreads = 1;

describe(`model folder ${path.relative(ROOT, DIR) || DIR}`, () => {
  it('passes the page manifest loader and its files match their entries', async () => {
    const m = parseManifest(fs.readFileSync(path.join(DIR, 'manifest.json'), 'utf8'));
    if (EXPECT_BODY_NULL) expect(m.body).toBeNull();
    expect(m.labels.length).toBeGreaterThan(0);
    for (const p of m.pairsSeen) expect(m.labels).toContain(p.next);
    for (const e of m.models) {
      const bytes = new Uint8Array(fs.readFileSync(path.join(DIR, e.file)));
      await verifyModelBytes(bytes, e.file, e.bytes, e.sha256);
    }
    expect(modelOf(m, 'macvae')).toBeDefined();
  }, 120_000);

  it('runs the page loop from the neutral pose over three labels', async () => {
    const m = parseManifest(fs.readFileSync(path.join(DIR, 'manifest.json'), 'utf8'));
    const e = modelOf(m, 'macvae')!;
    const bytes = new Uint8Array(fs.readFileSync(path.join(DIR, e.file)));
    const runner = await OrtStepRunner.create(ort, [{ kind: 'macvae', bytes, output: e.outputs[0].name }], {
      executionProviders: ['wasm'], graphOptimizationLevel: 'all',
    });
    const picks = [0, 1, 2].map((i) => m.labels[i % m.labels.length]);
    let t: Timeline = emptyTimeline(m.id);
    let h = emptyHistory();
    picks.forEach((label, i) => {
      const r = commit(t, h, { kind: 'insert', index: i, segment: newSegment(t, m, label, 500 + i) });
      t = r.timeline; h = r.history;
    });
    const steps: StepResult[] = [];
    const done = new Promise<void>((resolve, reject) => {
      const loop = new MultiActLoop({
        macvae: (b) => runner.macvae(b),
        actor: () => Promise.reject(new Error('no actor in this folder')),
      }, m, {
        step: (_i, r) => steps.push(r),
        state: (_id, s, err) => { if (s === 'error') reject(new Error(err?.message)); },
        idle: () => { if (steps.length === picks.length) resolve(); },
      });
      loop.setTimeline(t);
    });
    await done;
    expect(steps.length).toBe(picks.length);
    steps.forEach((r, i) => {
      expect(r.action.length, `step ${i}`).toBe(t.segments[i].duration * FRAME_DIM);
      for (const a of [r.transition, r.action]) for (let k = 0; k < a.length; k++) expect(Number.isFinite(a[k])).toBe(true);
    });
    await runner.release();
  }, 240_000); // generous: it took 32 s at load average 25 on the shared 2-core machine
});
