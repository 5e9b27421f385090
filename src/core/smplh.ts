/**
 * A user's SMPL-H model npz -> Body (DESIGN §2). Accepted layouts:
 * - AMASS/MANO "smplh" npz: v_template (N,3), f (F,3), weights (N,52), J_regressor (52,N),
 *   kintree_table (2,52), shapedirs (N,3,B), posedirs (N,3,459); extra keys (J, bs_style,
 *   bs_type, weights_prior, J_regressor_prior) are ignored.
 * - smplx-style npz (smplx package): the same keys plus hands_componentsl/r, hands_meanl/r.
 *   The hand PCA means are not applied: our poses are full axis-angle (as AMASS `poses`).
 * The rest shape is v_template + shapedirs . betas; rest joints = J_regressor @ rest shape.
 * Skin weights are reduced to the 4 largest per vertex and renormalised (Body holds 4).
 * The SMPL-H model is MPI-licensed: it is the user's file and is never redistributed.
 */
import { type Body, INFLUENCES, POSEDIRS_FEATURES, validateBody } from './body';
import { type NpyArray, parseNpz } from './npy';
import { JOINT_NAMES, NUM_JOINTS, PARENTS } from './skeleton';

const W = 'smplh.parseSmplhNpz';
const KEYS = ['v_template', 'f', 'weights', 'J_regressor', 'kintree_table', 'shapedirs', 'posedirs'] as const;

export interface SmplhOptions {
  /** Shape coefficients (at most the model's number of shape components). */
  betas?: ArrayLike<number>;
  /** Drop the pose correctives (faster skinning, less faithful). Default false. */
  withoutPosedirs?: boolean;
  name?: string;
}

export interface SmplhBody extends Body {
  /** Largest skin weight dropped by the top-4 reduction (0 when no vertex had more than 4). */
  droppedWeight: number;
}

function need(arrays: Map<string, NpyArray>, key: string): NpyArray {
  const a = arrays.get(key);
  if (!a) throw new Error(`${W}: missing key "${key}" (found: ${[...arrays.keys()].join(', ') || 'none'})`);
  if (a.strings) throw new Error(`${W}: key "${key}" holds strings (${a.dtype}), expected numbers`);
  return a;
}

function shapeIs(a: NpyArray, key: string, want: (number | null)[]): void {
  const ok = a.shape.length === want.length && want.every((d, i) => d === null || a.shape[i] === d);
  if (!ok) {
    const w = want.map((d) => (d === null ? '*' : String(d))).join(', ');
    throw new Error(`${W}: "${key}" has shape (${a.shape.join(', ')}), expected (${w})`);
  }
}

/** Numeric npy data to float32 without a float64 copy of large arrays. */
function toF32(a: NpyArray, key: string): Float32Array {
  const d = a.data;
  const out = new Float32Array(d.length);
  if (d instanceof BigInt64Array) for (let i = 0; i < d.length; i++) out[i] = Number(d[i]);
  else out.set(d as ArrayLike<number>);
  for (let i = 0; i < out.length; i++) {
    if (!Number.isFinite(out[i])) throw new Error(`${W}: "${key}" value ${out[i]} at flat index ${i} is not finite`);
  }
  return out;
}

function toF64(a: NpyArray): Float64Array {
  const d = a.data;
  if (d instanceof BigInt64Array) return Float64Array.from(d, (x) => Number(x));
  return Float64Array.from(d as ArrayLike<number>);
}

function parentsFrom(kt: NpyArray): Int32Array {
  shapeIs(kt, 'kintree_table', [2, NUM_JOINTS]);
  const v = toF64(kt);
  const parents = new Int32Array(NUM_JOINTS);
  for (let j = 0; j < NUM_JOINTS; j++) {
    const id = v[NUM_JOINTS + j];
    if (id !== j) throw new Error(`${W}: kintree_table[1][${j}] = ${id}, expected joint ids in order`);
    const p = v[j];
    // The root's parent is stored as -1 or as 2^32 - 1 (uint32 -1)
    parents[j] = p < 0 || p >= NUM_JOINTS ? -1 : p;
    if (parents[j] !== PARENTS[j]) {
      throw new Error(`${W}: kintree_table gives parent ${p} for joint ${j} (${JOINT_NAMES[j]}); SMPL-H has ${PARENTS[j]}`);
    }
  }
  return parents;
}

/** Area-weighted vertex normals (faces counter-clockwise seen from outside). */
export function vertexNormals(positions: Float32Array, faces: Uint32Array): Float32Array {
  const n = new Float32Array(positions.length);
  for (let f = 0; f < faces.length; f += 3) {
    const a = 3 * faces[f], b = 3 * faces[f + 1], c = 3 * faces[f + 2];
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (const i of [a, b, c]) { n[i] += nx; n[i + 1] += ny; n[i + 2] += nz; }
  }
  for (let i = 0; i < n.length; i += 3) {
    const l = Math.hypot(n[i], n[i + 1], n[i + 2]);
    if (l > 0) { n[i] /= l; n[i + 1] /= l; n[i + 2] /= l; } else { n[i + 1] = 1; }
  }
  return n;
}

/** Keeps the 4 largest weights per vertex, renormalised; returns the largest dropped weight. */
function topWeights(w: Float32Array, N: number, J: number, idx: Uint16Array, wts: Float32Array): number {
  let dropped = 0;
  const order = new Int32Array(J);
  for (let v = 0; v < N; v++) {
    const row = w.subarray(v * J, (v + 1) * J);
    for (let j = 0; j < J; j++) order[j] = j;
    order.sort((a, b) => row[b] - row[a] || a - b);
    let s = 0;
    for (let k = 0; k < INFLUENCES; k++) {
      const x = row[order[k]];
      if (x < 0) throw new Error(`${W}: "weights" has negative weight ${x} at vertex ${v}`);
      s += x;
    }
    if (!(s > 0)) throw new Error(`${W}: "weights" row of vertex ${v} has no positive weight`);
    if (J > INFLUENCES) dropped = Math.max(dropped, row[order[INFLUENCES]]);
    for (let k = 0; k < INFLUENCES; k++) {
      idx[INFLUENCES * v + k] = order[k];
      wts[INFLUENCES * v + k] = row[order[k]] / s;
    }
  }
  return dropped;
}

/** Parses a SMPL-H model npz into a Body; errors name the missing key or the wrong shape. */
export function parseSmplhNpz(bytes: ArrayBuffer | Uint8Array, opts: SmplhOptions = {}): SmplhBody {
  const arrays = parseNpz(bytes, KEYS);
  const vt = need(arrays, 'v_template');
  shapeIs(vt, 'v_template', [null, 3]);
  const N = vt.shape[0];
  if (N === 0) throw new Error(`${W}: "v_template" has no vertices`);
  const f = need(arrays, 'f');
  shapeIs(f, 'f', [null, 3]);
  const weights = need(arrays, 'weights');
  shapeIs(weights, 'weights', [N, NUM_JOINTS]);
  const jr = need(arrays, 'J_regressor');
  shapeIs(jr, 'J_regressor', [NUM_JOINTS, N]);
  const parents = parentsFrom(need(arrays, 'kintree_table'));

  const positions = toF32(vt, 'v_template');
  const betas = opts.betas ? Array.from(opts.betas) : [];
  if (betas.some((b) => !Number.isFinite(b))) throw new Error(`${W}: betas ${JSON.stringify(betas)} contain a non-finite value`);
  if (betas.length > 0) {
    const sd = need(arrays, 'shapedirs');
    shapeIs(sd, 'shapedirs', [N, 3, null]);
    const B = sd.shape[2];
    if (betas.length > B) throw new Error(`${W}: ${betas.length} betas given, "shapedirs" has ${B} components`);
    const S = toF32(sd, 'shapedirs');
    for (let i = 0; i < 3 * N; i++) {
      let d = 0;
      for (let b = 0; b < betas.length; b++) d += S[i * B + b] * betas[b];
      positions[i] += d;
    }
  }
  const faceVals = toF64(f);
  const faces = new Uint32Array(faceVals.length);
  for (let i = 0; i < faceVals.length; i++) {
    const x = faceVals[i];
    if (!(Number.isInteger(x) && x >= 0 && x < N)) throw new Error(`${W}: "f"[${Math.floor(i / 3)}] has vertex index ${x} outside [0, ${N})`);
    faces[i] = x;
  }
  // Rest joints = J_regressor @ rest shape, accumulated in float64.
  const R = toF32(jr, 'J_regressor');
  const restJoints = new Float32Array(3 * NUM_JOINTS);
  for (let j = 0; j < NUM_JOINTS; j++) {
    let x = 0, y = 0, z = 0;
    for (let v = 0; v < N; v++) {
      const r = R[j * N + v];
      if (r === 0) continue;
      x += r * positions[3 * v]; y += r * positions[3 * v + 1]; z += r * positions[3 * v + 2];
    }
    restJoints[3 * j] = x; restJoints[3 * j + 1] = y; restJoints[3 * j + 2] = z;
  }
  const skinIndices = new Uint16Array(INFLUENCES * N);
  const skinWeights = new Float32Array(INFLUENCES * N);
  const droppedWeight = topWeights(toF32(weights, 'weights'), N, NUM_JOINTS, skinIndices, skinWeights);

  const body: SmplhBody = {
    name: opts.name ?? 'SMPL-H (user file)',
    jointNames: [...JOINT_NAMES],
    parents, restJoints, positions, normals: vertexNormals(positions, faces), faces,
    skinIndices, skinWeights, droppedWeight,
    license: 'SMPL-H model licence (MPI), user-supplied; not redistributed',
    notice: 'SMPL-H body model: Max Planck Society. Loaded from your own file; it stays on your machine.',
  };
  const pd = arrays.get('posedirs');
  if (pd && !opts.withoutPosedirs) {
    const ok3 = pd.shape.length === 3 && pd.shape[0] === N && pd.shape[1] === 3 && pd.shape[2] === POSEDIRS_FEATURES;
    const ok2 = pd.shape.length === 2 && pd.shape[0] === 3 * N && pd.shape[1] === POSEDIRS_FEATURES;
    if (!ok3 && !ok2) {
      throw new Error(`${W}: "posedirs" has shape (${pd.shape.join(', ')}), expected (${N}, 3, ${POSEDIRS_FEATURES})`);
    }
    body.posedirs = toF32(pd, 'posedirs');
  }
  validateBody(body, W);
  return body;
}
