import { describe, expect, it } from 'vitest';
import { parseSmplhNpz } from '../../../src/core/smplh';
import { type NpyArray, writeNpz } from '../../../src/core/npy';
import { forwardKinematics } from '../../../src/core/kinematics';
import { skinVertices } from '../../../src/core/skinning';
import { FRAME_DIM, axisAngleToFrame, restFrame } from '../../../src/core/frame';
import { PARENTS } from '../../../src/core/skeleton';
import { prng } from './tinyBody';

const N = 40, F = 30, B = 16;

/** A random model in the real SMPL-H npz layout (small N). */
function model(seed: number, layout: 'smplh' | 'smplx', rootParent: 'u4' | 'i8' | 'i4' = 'i8'): Record<string, NpyArray> {
  const r = prng(seed);
  const rnd = (n: number, s = 1) => new Float64Array(n).map(() => (r() - 0.5) * s);
  const weights = new Float64Array(N * 52);
  for (let v = 0; v < N; v++) {
    // 6 influences per vertex, so the top-4 reduction is exercised
    let s = 0;
    const js = new Set<number>();
    while (js.size < 6) js.add(Math.floor(r() * 52));
    const ws = [...js].map((j, k) => [j, 0.5 ** k * (0.9 + 0.1 * r())] as const);
    for (const [, w] of ws) s += w;
    for (const [j, w] of ws) weights[v * 52 + j] = w / s;
  }
  const jreg = new Float64Array(52 * N);
  for (let j = 0; j < 52; j++) {
    const vs = [Math.floor(r() * N), Math.floor(r() * N), Math.floor(r() * N)];
    for (const v of vs) jreg[j * N + v] += 1 / 3;
  }
  const kt = [...PARENTS].map((p) => (p < 0 ? (rootParent === 'i4' ? -1 : 4294967295) : p)).concat([...Array(52).keys()]);
  const faces = new Uint32Array(3 * F).map(() => Math.floor(r() * N));
  const m: Record<string, NpyArray> = {
    v_template: { dtype: '<f8', shape: [N, 3], data: rnd(3 * N, 1.6) },
    f: layout === 'smplh' ? { dtype: '<u4', shape: [F, 3], data: faces } : { dtype: '<i8', shape: [F, 3], data: BigInt64Array.from(faces, (x) => BigInt(x)) },
    weights: { dtype: '<f8', shape: [N, 52], data: weights },
    J_regressor: { dtype: '<f8', shape: [52, N], data: jreg },
    kintree_table: rootParent === 'u4' ? { dtype: '<u4', shape: [2, 52], data: Uint32Array.from(kt) }
      : rootParent === 'i4' ? { dtype: '<i4', shape: [2, 52], data: Int32Array.from(kt) }
        : { dtype: '<i8', shape: [2, 52], data: BigInt64Array.from(kt, (x) => BigInt(x)) },
    shapedirs: { dtype: '<f8', shape: [N, 3, B], data: rnd(3 * N * B, 0.02) },
    posedirs: { dtype: '<f8', shape: [N, 3, 459], data: rnd(3 * N * 459, 0.01) },
  };
  if (layout === 'smplh') {
    m.J = { dtype: '<f8', shape: [52, 3], data: rnd(156) };
    m.bs_style = { dtype: '|u1', shape: [3], data: new Uint8Array([108, 98, 115]) };
  } else {
    m.hands_meanl = { dtype: '<f8', shape: [45], data: rnd(45) };
    m.hands_meanr = { dtype: '<f8', shape: [45], data: rnd(45) };
    m.hands_componentsl = { dtype: '<f8', shape: [45, 45], data: rnd(45 * 45) };
    m.hands_componentsr = { dtype: '<f8', shape: [45, 45], data: rnd(45 * 45) };
  }
  return m;
}

const d = (a: NpyArray) => a.data as Float64Array;

describe('parseSmplhNpz', () => {
  for (const [layout, compress, root] of [['smplh', false, 'i8'], ['smplx', true, 'u4'], ['smplh', true, 'i4']] as const) {
    it(`reads the ${layout} layout (${compress ? 'deflated' : 'stored'}, kintree ${root})`, () => {
      const m = model(1, layout, root);
      const body = parseSmplhNpz(writeNpz(m, compress));
      expect(body.positions.length).toBe(3 * N);
      expect([...body.parents]).toEqual([...PARENTS]);
      expect([...body.faces]).toEqual(Array.from(m.f.data as ArrayLike<number | bigint>, Number));
      // rest joints = J_regressor @ v_template
      const vt = d(m.v_template), jr = d(m.J_regressor);
      for (let j = 0; j < 52; j++) for (let c = 0; c < 3; c++) {
        let s = 0;
        for (let v = 0; v < N; v++) s += jr[j * N + v] * vt[3 * v + c];
        expect(body.restJoints[3 * j + c]).toBeCloseTo(s, 5);
      }
      // top-4 weights, renormalised, largest first
      const w = d(m.weights);
      for (let v = 0; v < N; v++) {
        const row = [...w.subarray(v * 52, v * 52 + 52)];
        const top = row.map((x, j) => [x, j]).sort((a, b) => b[0] - a[0]).slice(0, 4);
        const s = top.reduce((a, [x]) => a + x, 0);
        top.forEach(([x, j], k) => {
          expect(body.skinIndices[4 * v + k]).toBe(j);
          expect(body.skinWeights[4 * v + k]).toBeCloseTo(x / s, 6);
        });
      }
      expect(body.droppedWeight).toBeGreaterThan(0);
      // posedirs (N,3,459) flattened to [N*3, 459]
      expect(body.posedirs!.length).toBe(N * 3 * 459);
      expect(body.posedirs![(3 * 7 + 2) * 459 + 100]).toBeCloseTo(d(m.posedirs)[(7 * 3 + 2) * 459 + 100], 6);
    });
  }

  it('applies betas through shapedirs before regressing joints', () => {
    const m = model(2, 'smplh');
    const betas = [0.5, -1, 2];
    const body = parseSmplhNpz(writeNpz(m), { betas });
    const sd = d(m.shapedirs), vt = d(m.v_template), jr = d(m.J_regressor);
    const shaped = vt.map((x, i) => x + betas.reduce((a, b, k) => a + sd[i * B + k] * b, 0));
    for (let i = 0; i < 3 * N; i++) expect(body.positions[i]).toBeCloseTo(shaped[i], 5);
    let s = 0;
    for (let v = 0; v < N; v++) s += jr[5 * N + v] * shaped[3 * v + 1];
    expect(body.restJoints[3 * 5 + 1]).toBeCloseTo(s, 5);
  });

  it('drives FK and skinning: rest pose gives the rest mesh, correctives move a posed mesh', () => {
    const body = parseSmplhNpz(writeNpz(model(3, 'smplh')));
    const rot = new Float32Array(52 * 9), pos = new Float32Array(52 * 3);
    forwardKinematics(body, restFrame(new Float32Array(FRAME_DIM)) as Float32Array, 0, rot, pos);
    for (let j = 0; j < 156; j++) expect(pos[j]).toBeCloseTo(body.restJoints[j], 6);
    const rest = skinVertices(body, rot, pos, new Float32Array(3 * N));
    for (let i = 0; i < 3 * N; i++) expect(rest[i]).toBeCloseTo(body.positions[i], 5);
    const poses = new Float64Array(156);
    poses.set([0.8, 0, 0], 3 * 4);
    forwardKinematics(body, axisAngleToFrame(poses, 0, [0, 0, 0], 0, new Float32Array(FRAME_DIM)) as Float32Array, 0, rot, pos);
    const withDirs = skinVertices(body, rot, pos, new Float32Array(3 * N));
    const plain = skinVertices({ ...body, posedirs: undefined }, rot, pos, new Float32Array(3 * N));
    let diff = 0;
    for (let i = 0; i < 3 * N; i++) diff = Math.max(diff, Math.abs(withDirs[i] - plain[i]));
    expect(diff).toBeGreaterThan(1e-4);
    expect(parseSmplhNpz(writeNpz(model(3, 'smplh')), { withoutPosedirs: true }).posedirs).toBeUndefined();
  });

  it('names the missing key or the wrong shape', () => {
    for (const key of ['v_template', 'f', 'weights', 'J_regressor', 'kintree_table']) {
      const m = model(4, 'smplh');
      delete m[key];
      expect(() => parseSmplhNpz(writeNpz(m))).toThrow(new RegExp(`smplh\\.parseSmplhNpz: missing key "${key}"`));
    }
    const m1 = model(4, 'smplh');
    m1.J_regressor = { dtype: '<f8', shape: [24, N], data: new Float64Array(24 * N) };
    expect(() => parseSmplhNpz(writeNpz(m1))).toThrow(/"J_regressor" has shape \(24, 40\), expected \(52, 40\)/);
    const m2 = model(4, 'smplh');
    m2.posedirs = { dtype: '<f8', shape: [N, 3, 207], data: new Float64Array(N * 3 * 207) };
    expect(() => parseSmplhNpz(writeNpz(m2))).toThrow(/"posedirs" has shape \(40, 3, 207\)/);
    const m3 = model(4, 'smplh');
    delete m3.shapedirs;
    expect(() => parseSmplhNpz(writeNpz(m3), { betas: [1] })).toThrow(/missing key "shapedirs"/);
    expect(() => parseSmplhNpz(writeNpz(model(4, 'smplh')), { betas: new Array(17).fill(0) })).toThrow(/17 betas given, "shapedirs" has 16/);
    const m4 = model(4, 'smplh');
    (m4.kintree_table.data as BigInt64Array)[18] = 15n;
    expect(() => parseSmplhNpz(writeNpz(m4))).toThrow(/parent 15 for joint 18 \(left_elbow\); SMPL-H has 16/);
    const m5 = model(4, 'smplh');
    (m5.f.data as Uint32Array)[7] = N;
    expect(() => parseSmplhNpz(writeNpz(m5))).toThrow(/"f"\[2\] has vertex index 40/);
  });
});
