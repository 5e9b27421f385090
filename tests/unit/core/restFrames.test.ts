import fs from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import * as ort from 'onnxruntime-web';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM } from '../../../src/core/frame';
import { forwardKinematics } from '../../../src/core/kinematics';
import { parseManifest } from '../../../src/core/manifest';
import { smplhMap } from '../../../src/core/motionExport';
import { invertPoseMap, isIdentityMap, legLength, mapFrames, poseMap, restFrames } from '../../../src/core/restFrames';
import { normals } from '../../../src/core/rng';
import { rot6dToMatrix } from '../../../src/core/rotations';
import { JOINT_NAMES, PARENTS } from '../../../src/core/skeleton';
import { referenceFloorY, referenceSkeleton } from '../../../src/core/smplhReference';
import { OrtStepRunner } from '../../../src/worker/ortRunner';
import { randomFrames } from '../viewer/randomFrames';

const ROOT = path.resolve(__dirname, '../../..');
const BODY = path.join(ROOT, 'public/models/body.bin');
const MODELS = path.join(ROOT, 'public/models');
const ix = (n: string) => JOINT_NAMES.indexOf(n);
const DEG = 180 / Math.PI;

function angleOf(m: Float64Array): number {
  return Math.acos(Math.min(1, Math.max(-1, (m[0] + m[4] + m[8] - 1) / 2))) * DEG;
}

describe('the anthropometric SMPL-H-layout reference skeleton', () => {
  it('is a plausible human: 1.7 m, legs 0.49 H, arm span about H, pelvis off the origin', () => {
    const r = referenceSkeleton();
    const y = (n: string) => r[3 * ix(n) + 1] - referenceFloorY();
    expect(y('head')).toBeGreaterThan(1.4);
    expect(y('head')).toBeLessThan(1.6);
    expect(legLength(r) / 1.7).toBeGreaterThan(0.45);
    expect(legLength(r) / 1.7).toBeLessThan(0.52);
    const span = r[3 * ix('left_middle3')] - r[3 * ix('right_middle3')];
    expect(span / 1.7).toBeGreaterThan(0.9);
    expect(span / 1.7).toBeLessThan(1.08); // (middle3 is the last knuckle, short of the tip)
    expect(Math.abs(r[1])).toBeGreaterThan(0.05); // J_0 is not the origin, as in SMPL-H
    for (let j = 1; j < 52; j++) {
      const p = PARENTS[j];
      expect(Math.hypot(r[3 * j] - r[3 * p], r[3 * j + 1] - r[3 * p + 1], r[3 * j + 2] - r[3 * p + 2])).toBeGreaterThan(0.005);
    }
  });
});

describe('rest-frame mapping', () => {
  const ours = fs.existsSync(BODY) ? parseBodyAsset(new Uint8Array(fs.readFileSync(BODY))).restJoints : referenceSkeleton(1.6);
  const ref = referenceSkeleton();

  it('is the identity between a skeleton and itself (same kind), and inverts exactly', () => {
    expect(isIdentityMap(poseMap(ours, 'rig', ours, 'rig'))).toBe(true);
    expect(isIdentityMap(smplhMap(ours, 'smplh', ref))).toBe(true);
    // (with a ground lift: withGroundLift's, 3.6 cm for a 1.82 m body with 8 cm soles)
    const m = { ...poseMap(ours, 'rig', ref, 'smplh'), lift: 0.036 };
    expect(isIdentityMap(m)).toBe(false);
    expect(isIdentityMap({ ...poseMap(ours, 'rig', ours, 'rig'), lift: 0.036 })).toBe(false);
    const f = randomFrames(5, 11);
    const back = mapFrames(invertPoseMap(m), mapFrames(m, f));
    const A = new Float64Array(9), B = new Float64Array(9);
    for (let t = 0; t < 5; t++) {
      for (let k = 0; k < 52; k++) {
        rot6dToMatrix(f, t * FRAME_DIM + 6 * k, A, 0);
        rot6dToMatrix(back, t * FRAME_DIM + 6 * k, B, 0);
        for (let i = 0; i < 9; i++) expect(Math.abs(A[i] - B[i])).toBeLessThan(1e-6);
      }
      for (let c = 312; c < 315; c++) expect(Math.abs(back[t * FRAME_DIM + c] - f[t * FRAME_DIM + c])).toBeLessThan(1e-6);
    }
  });

  it('keeps every limb bone pointing the same way in the world, and the joints anatomical frames equal', () => {
    const m = poseMap(ours, 'rig', ref, 'smplh');
    const f = randomFrames(4, 5);
    const g = mapFrames(m, f);
    const Ka = restFrames(ours, 'rig'), Kb = restFrames(ref, 'smplh');
    const rA = new Float64Array(52 * 9), pA = new Float64Array(52 * 3), rB = new Float64Array(52 * 9), pB = new Float64Array(52 * 3);
    for (let t = 0; t < 4; t++) {
      forwardKinematics({ parents: PARENTS as Int32Array, restJoints: ours }, f, t * FRAME_DIM, rA, pA);
      forwardKinematics({ parents: PARENTS as Int32Array, restJoints: ref }, g, t * FRAME_DIM, rB, pB);
      // G_j K_j (our rig) == G'_j K'_j (SMPL-H) for every joint
      for (let j = 0; j < 52; j++) {
        for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) {
          let a = 0, b = 0;
          for (let k = 0; k < 3; k++) { a += rA[9 * j + 3 * r + k] * Ka[9 * j + 3 * k + c]; b += rB[9 * j + 3 * r + k] * Kb[9 * j + 3 * k + c]; }
          expect(Math.abs(a - b)).toBeLessThan(1e-5);
        }
      }
      for (const [a, b] of [['left_hip', 'left_knee'], ['left_knee', 'left_ankle'], ['right_shoulder', 'right_elbow'], ['left_elbow', 'left_wrist']]) {
        const dir = (P: Float64Array) => {
          const v = [0, 1, 2].map((c) => P[3 * ix(b) + c] - P[3 * ix(a) + c]);
          const n = Math.hypot(...v);
          return v.map((x) => x / n);
        };
        const da = dir(pA), db = dir(pB);
        for (let c = 0; c < 3; c++) expect(Math.abs(da[c] - db[c])).toBeLessThan(1e-5);
      }
      // pelvis world position scales by the leg length ratio: feet on z = 0 stay there
      for (let c = 0; c < 3; c++) expect(pB[c]).toBeCloseTo(pA[c] * m.scale, 5);
    }
  });

  it.skipIf(!fs.existsSync(path.join(MODELS, 'actor.onnx')))('puts the bundled model\'s standing frames upright on SMPL-H: root < 10 deg, spine joints < 10 deg', async () => {
    const man = parseManifest(fs.readFileSync(path.join(MODELS, 'manifest.json'), 'utf8'));
    const e = man.models.find((x) => x.kind === 'actor')!;
    const macvae = man.models.find((x) => x.kind === 'macvae')!;
    ort.env.wasm.numThreads = 1;
    const runner = await OrtStepRunner.create(ort, [
      { kind: 'actor', bytes: new Uint8Array(fs.readFileSync(path.join(MODELS, e.file))), output: e.outputs[0].name },
      { kind: 'macvae', bytes: new Uint8Array(fs.readFileSync(path.join(MODELS, macvae.file))), output: macvae.outputs[0].name },
    ], { executionProviders: ['wasm'] });
    const B = 8, L = 60;
    const stand = man.labels.indexOf('stand');
    expect(stand).toBeGreaterThanOrEqual(0);
    const out = await runner.actor({ batch: B, action: new Array(B).fill(stand), style: new Array(B).fill(Math.max(0, man.styles.indexOf('normal'))), length: new Array(B).fill(L), z: normals(17, B * e.latent) });
    await runner.release();
    const m = smplhMap(ours, 'rig', ref);
    const R = new Float64Array(9);
    const tilt = (f: Float32Array, o: number) => { rot6dToMatrix(f, o, R, 0); return Math.acos(Math.min(1, R[7])) * DEG; }; // body up (col 1) . world z
    const before: number[] = [], after: number[] = [];
    const spine: number[][] = [[], [], []];
    for (let b = 0; b < B; b++) {
      const raw = out.slice(b * 120 * FRAME_DIM, (b * 120 + L) * FRAME_DIM);
      const mapped = mapFrames(m, raw);
      const med: number[][] = [[], [], []];
      for (let t = 0; t < L; t++) {
        before.push(tilt(raw, t * FRAME_DIM));
        after.push(tilt(mapped, t * FRAME_DIM));
        ['spine1', 'spine2', 'spine3'].forEach((n, i) => { rot6dToMatrix(mapped, t * FRAME_DIM + 6 * ix(n), R, 0); med[i].push(angleOf(R)); });
      }
      med.forEach((v, i) => { v.sort((x, y) => x - y); spine[i].push(v[v.length >> 1]); });
    }
    const mx = (v: number[]) => Math.max(...v);
    console.log(`stand, ${B} samples x ${L} frames: root tilt before ${mx(before).toFixed(1)} deg max, after ${mx(after).toFixed(1)} deg max; per-sample median bend spine1/2/3 at most ${spine.map((v) => mx(v).toFixed(1)).join(' / ')} deg`);
    expect(Math.min(...before)).toBeGreaterThan(15); // the rig's own frames lean (the 25 deg)
    expect(mx(after)).toBeLessThan(10);
    for (const v of spine) expect(mx(v)).toBeLessThan(10);
  }, 120_000);
});
