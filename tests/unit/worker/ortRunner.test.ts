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

async function loadRunner(d: string) {
  const m = parseManifest(fs.readFileSync(path.join(d, 'manifest.json'), 'utf8'));
  const specs = [];
  for (const e of m.models) {
    const bytes = new Uint8Array(fs.readFileSync(path.join(d, e.file)));
    await verifyModelBytes(bytes, e.file, e.bytes, e.sha256);
    specs.push({ kind: e.kind, bytes, output: e.outputs[0].name });
  }
  const runner = await OrtStepRunner.create(ort, specs, { executionProviders: ['wasm'], graphOptimizationLevel: 'all' });
  return { m, runner };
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
});
