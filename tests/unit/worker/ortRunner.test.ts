/**
 * The real models through onnxruntime-web's WASM backend in Node: the committed bundle
 * (public/models) when present, else the untrained dev bundle (export/.cache/devbundle).
 * Skipped only when neither exists (a fresh checkout before any bundle was built).
 */
import { describe, expect, it } from 'vitest';
import fs from 'node:fs';
import path from 'node:path';
import * as ort from 'onnxruntime-web';
import { OrtStepRunner, verifyModelBytes } from '../../../src/worker/ortRunner';
import { parseManifest, modelOf } from '../../../src/core/manifest';
import { MultiActLoop, assemble } from '../../../src/core/multiact';
import { applyEdit, emptyTimeline, newSegment, type Timeline } from '../../../src/core/timeline';

const ROOT = path.resolve(__dirname, '../../..');
const BUNDLES = [path.join(ROOT, 'public/models'), path.join(ROOT, 'export/.cache/devbundle')];
const dir = BUNDLES.find((d) => fs.existsSync(path.join(d, 'manifest.json')) && fs.existsSync(path.join(d, 'macvae.onnx')));

ort.env.wasm.numThreads = 1;

function flat(v: unknown): number[] {
  return Array.isArray(v) ? v.flatMap(flat) : [v as number];
}

async function readSpecs(d: string) {
  const m = parseManifest(fs.readFileSync(path.join(d, 'manifest.json'), 'utf8'));
  const specs = [];
  for (const e of m.models) {
    const bytes = new Uint8Array(fs.readFileSync(path.join(d, e.file)));
    await verifyModelBytes(bytes, e.file, e.bytes, e.sha256);
    specs.push({ kind: e.kind, bytes, output: e.outputs[0].name });
  }
  return { m, specs };
}

const OPTIONS = { executionProviders: ['wasm'], graphOptimizationLevel: 'all' } as const;

async function loadRunner(d: string) {
  const { m, specs } = await readSpecs(d);
  const runner = await OrtStepRunner.create(ort, specs, OPTIONS);
  return { m, runner };
}

/** onnxruntime with its session creations counted. */
function countingOrt() {
  const counted = {
    creates: 0,
    Tensor: ort.Tensor,
    InferenceSession: {
      create: (...a: Parameters<typeof ort.InferenceSession.create>) => { counted.creates++; return ort.InferenceSession.create(...a); },
    },
  };
  return counted as typeof counted & Pick<typeof ort, 'Tensor' | 'InferenceSession'>;
}

/** A fixed MACVAE batch: a standing pose (identity 6D rows) as the previous motion, zero noise. */
function standingBatch(latent: number, action: number) {
  const prev = new Float32Array(120 * 315);
  for (let f = 0; f < 4; f++) for (let k = 0; k < 52; k++) { prev[f * 315 + 6 * k] = 1; prev[f * 315 + 6 * k + 4] = 1; }
  return { batch: 1, prev, prevLen: [4], transLen: [10], currLen: [30], action: [action], style: [0], zP: new Float32Array(latent), zC: new Float32Array(latent) };
}

describe.skipIf(!dir)(`ortRunner on ${dir ? path.relative(ROOT, dir) : 'no bundle'}`, () => {
  it('reproduces the Python step vectors (macvae_step.json, actor_step.json)', async () => {
    const { m, runner } = await loadRunner(dir!);
    let checked = 0;
    for (const kind of ['macvae', 'actor'] as const) {
      // The dev bundle carries its vectors; the committed bundle's are tests/fixtures/<kind>_step.json.
      const f = [path.join(dir!, `${kind}_step.json`), path.join(ROOT, 'tests/fixtures', `${kind}_step.json`)].find((x) => fs.existsSync(x));
      if (!f || !modelOf(m, kind)) continue;
      const v = JSON.parse(fs.readFileSync(f, 'utf8'));
      const B = v.batch as number;
      const ints = (k: string) => flat(v.inputs[k]);
      const out = kind === 'macvae'
        ? await runner.macvae({
          batch: B, prev: Float32Array.from(flat(v.inputs.prev)), prevLen: ints('prev_len'), transLen: ints('trans_len'),
          currLen: ints('curr_len'), action: ints('action'), style: ints('style'),
          zP: Float32Array.from(flat(v.inputs.z_p)), zC: Float32Array.from(flat(v.inputs.z_c)),
        })
        : await runner.actor({
          batch: B, action: ints('action'), style: ints('style'), length: ints('length'), z: Float32Array.from(flat(v.inputs.z)),
        });
      const want = flat(v.outputs.motion);
      expect(out.length).toBe(want.length);
      let maxDiff = 0;
      for (let i = 0; i < want.length; i++) maxDiff = Math.max(maxDiff, Math.abs(out[i] - want[i]));
      console.log(`${kind}: max |web - python| = ${maxDiff.toExponential(2)} (tolerance ${v.tolerance})`);
      expect(maxDiff).toBeLessThan(v.tolerance);
      checked++;
    }
    expect(checked).toBeGreaterThan(0); // a bundle without any step vector is a failure, not a pass
    await runner.release();
  });

  it('runs the MultiAct loop for 4 chips, deterministically, and times each step', async () => {
    const { m, runner } = await loadRunner(dir!);
    let t: Timeline = emptyTimeline(m.id);
    m.labels.slice(0, 4).forEach((l, i) => {
      t = applyEdit(t, { kind: 'insert', index: t.segments.length, segment: newSegment(t, m, l, 1000 + i, m.styles[0]) }).timeline;
    });
    const run = () => new Promise<Float32Array>((resolve, reject) => {
      const loop = new MultiActLoop(runner, m, {
        idle: () => resolve(assemble(loop.results())),
        state: (_id, s, e) => { if (s === 'error') reject(new Error(e?.message)); },
      });
      loop.setTimeline(t);
    });
    const t0 = performance.now();
    const a = await run();
    const ms = performance.now() - t0;
    const b = await run();
    const frames = a.length / 315;
    console.log(`4 steps, ${frames} frames: ${ms.toFixed(0)} ms (${(ms / 4).toFixed(0)} ms/step, WASM 1 thread, Node)`);
    expect(frames).toBeGreaterThan(100);
    expect(a.every(Number.isFinite)).toBe(true);
    expect(b).toEqual(a);
    await runner.release();
  }, 120000);

  it('rejects a corrupt model file by size and hash', async () => {
    const m = parseManifest(fs.readFileSync(path.join(dir!, 'manifest.json'), 'utf8'));
    const e = modelOf(m, 'macvae')!;
    const bytes = new Uint8Array(fs.readFileSync(path.join(dir!, e.file)));
    await expect(verifyModelBytes(bytes.subarray(0, 100), e.file, e.bytes, e.sha256)).rejects.toThrow(/has 100 bytes, the manifest says/);
    const flipped = bytes.slice();
    flipped[5000] ^= 0xff;
    await expect(verifyModelBytes(flipped, e.file, e.bytes, e.sha256)).rejects.toThrow(/is corrupt: sha256/);
  });

  it('defers the MACVAE session until its first step, with the same output', async () => {
    const { m, specs } = await readSpecs(dir!);
    if (!modelOf(m, 'actor')) return; // nothing to defer without an actor model
    const latent = modelOf(m, 'macvae')!.latent;
    const eager = await OrtStepRunner.create(ort, specs, OPTIONS);
    const want = await eager.macvae(standingBatch(latent, 1));
    await eager.release();

    const c = countingOrt();
    const lazy = await OrtStepRunner.create(c, specs, OPTIONS, { defer: 'macvae' });
    expect(c.creates).toBe(1); // the actor session only
    await lazy.actor({ batch: 1, action: [0], style: [0], length: [40], z: new Float32Array(latent) });
    expect(c.creates).toBe(1);
    // Two steps at once share one creation.
    const [a, b] = await Promise.all([lazy.macvae(standingBatch(latent, 1)), lazy.macvae(standingBatch(latent, 1))]);
    expect(c.creates).toBe(2);
    expect(a).toEqual(want);
    expect(b).toEqual(want);
    await lazy.macvae(standingBatch(latent, 1));
    expect(c.creates).toBe(2); // made once
    await lazy.release();
  }, 60000);

  it('gives a model its own session options, and ACTOR without the graph optimiser computes the same motion (to rounding)', async () => {
    const { m, specs } = await readSpecs(dir!);
    const actor = modelOf(m, 'actor');
    if (!actor) return;
    const seen: { graphOptimizationLevel?: string }[] = [];
    const spy = {
      Tensor: ort.Tensor,
      InferenceSession: {
        create: (bytes: Uint8Array, o: ort.InferenceSession.SessionOptions) => { seen.push(o); return ort.InferenceSession.create(bytes, o); },
      },
    } as unknown as Pick<typeof ort, 'Tensor' | 'InferenceSession'>;
    // what the worker makes on WASM (generator.worker.ts): ACTOR 'disabled', MACVAE the runner's 'all'
    const own = specs.map((sp) => (sp.kind === 'actor' ? { ...sp, options: { graphOptimizationLevel: 'disabled' as const } } : sp));
    const plain = await OrtStepRunner.create(ort, specs, OPTIONS);
    const quick = await OrtStepRunner.create(spy, own, OPTIONS);
    expect(seen.map((o) => o.graphOptimizationLevel).sort()).toEqual(['all', 'disabled']);
    for (const action of [0, 3]) {
      const b = () => ({ batch: 1, action: [action], style: [0], length: [40], z: Float32Array.from({ length: actor.latent }, (_, i) => Math.sin(i + action)) });
      const [x, y] = [await quick.actor(b()), await plain.actor(b())];
      let d = 0;
      for (let i = 0; i < x.length; i++) d = Math.max(d, Math.abs(x[i] - y[i]));
      expect(d).toBeLessThan(1e-5); // float rounding of fused vs unfused ops, no more
      expect(x.some((v) => v !== 0)).toBe(true);
    }
    await plain.release();
    await quick.release();
  }, 60000);

  it('reports a deferred MACVAE model that does not load as that step\'s error, not as a crash', async () => {
    const { m, specs } = await readSpecs(dir!);
    if (!modelOf(m, 'actor')) return;
    const broken = specs.map((s) => (s.kind === 'macvae' ? { ...s, bytes: s.bytes.subarray(0, 4096) } : s));
    const r = await OrtStepRunner.create(ort, broken, OPTIONS, { defer: 'macvae' });
    const latent = modelOf(m, 'macvae')!.latent;
    await expect(r.macvae(standingBatch(latent, 0))).rejects.toThrow(/ortRunner: could not load the macvae model/);
    await expect(r.macvae(standingBatch(latent, 0))).rejects.toThrow(/could not load the macvae model/); // again, not a crash
    const out = await r.actor({ batch: 1, action: [0], style: [0], length: [40], z: new Float32Array(latent) });
    expect(out.length).toBe(120 * 315); // the actor session still answers
    await r.release();
    // Eagerly, the same bytes fail at create.
    await expect(OrtStepRunner.create(ort, broken, OPTIONS)).rejects.toThrow(/could not load the macvae model/);
  }, 60000);
});
