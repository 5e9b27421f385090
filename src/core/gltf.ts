/**
 * Binary glTF 2.0 (GLB) of a skinned body with its animations, written directly (no three.js).
 *
 * - The up-axis change is baked into the data: the mesh, skin and joints stay in the body frame
 *   (Y up, faces +Z, the glTF convention), and the root joint's animated rotation and translation
 *   are A R_0 and A (J_0 + x), with A = Rx(-90 deg) taking the contracts' Z-up world to glTF's Y-up.
 *   So the skinned mesh node and the root joint are scene roots (no wrapper node).
 * - Joint node j rests at J_j - J_P[j] (root: J_0) with identity rotation: the bind pose is the rest
 *   T-pose, and the inverse bind matrices are exactly translations by -J_j.
 * - Animations: one per clip, all joints' rotations (LINEAR = slerp) and the root's translation;
 *   quaternion signs kept continuous.
 */
import type { Body } from './body';
import { FRAME_DIM, TRANS_OFFSET } from './frame';
import type { ExportClip } from './motionExport';
import { matrixToQuat, rot6dToMatrix } from './rotations';
import { NUM_JOINTS } from './skeleton';

export interface GlbInput {
  body: Body;
  /** N * 315 frames in `body`'s own rest frames. */
  frames: Float32Array;
  fps: number;
  /** Animations to write; each names frames [start, end). */
  clips: readonly ExportClip[];
  sceneName: string;
  generator?: string;
}

const W = 'gltf.writeGlb';
const FLOAT = 5126, USHORT = 5123, UINT = 5125;
const ARRAY_BUFFER = 34962, ELEMENT_ARRAY_BUFFER = 34963;

type Json = Record<string, unknown>;

/** Accumulates the binary chunk, 4-byte aligned views. */
class BinBuilder {
  private parts: Uint8Array[] = [];
  private length = 0;
  readonly views: Json[] = [];
  readonly accessors: Json[] = [];

  view(data: ArrayBufferView, target?: number): number {
    const pad = (4 - (this.length % 4)) % 4;
    if (pad) { this.parts.push(new Uint8Array(pad)); this.length += pad; }
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const v: Json = { buffer: 0, byteOffset: this.length, byteLength: bytes.byteLength };
    if (target) v.target = target;
    this.parts.push(bytes);
    this.length += bytes.byteLength;
    this.views.push(v);
    return this.views.length - 1;
  }

  accessor(data: Float32Array | Uint16Array | Uint32Array, type: string, width: number, opts: { target?: number; minMax?: boolean } = {}): number {
    const componentType = data instanceof Float32Array ? FLOAT : data instanceof Uint16Array ? USHORT : UINT;
    const a: Json = { bufferView: this.view(data, opts.target), componentType, count: data.length / width, type };
    if (opts.minMax) {
      const mn = new Array<number>(width).fill(Infinity), mx = new Array<number>(width).fill(-Infinity);
      for (let i = 0; i < data.length; i++) { const k = i % width; mn[k] = Math.min(mn[k], data[i]); mx[k] = Math.max(mx[k], data[i]); }
      a.min = mn; a.max = mx;
    }
    this.accessors.push(a);
    return this.accessors.length - 1;
  }

  bytes(): Uint8Array {
    const pad = (4 - (this.length % 4)) % 4;
    const out = new Uint8Array(this.length + pad);
    let o = 0;
    for (const p of this.parts) { out.set(p, o); o += p.byteLength; }
    return out;
  }
}

/** Unit normals in float32 (the validator checks |n| = 1). */
function unitNormals(n: Float32Array): Float32Array {
  const out = new Float32Array(n.length);
  for (let i = 0; i < n.length; i += 3) {
    const l = Math.hypot(n[i], n[i + 1], n[i + 2]);
    if (l > 0) { out[i] = n[i] / l; out[i + 1] = n[i + 1] / l; out[i + 2] = n[i + 2] / l; } else out[i + 1] = 1;
  }
  return out;
}

/** Weights renormalised in float32; a zero weight gets joint 0, so no joint repeats with weight. */
function skinData(body: Body): { joints: Uint16Array; weights: Float32Array } {
  const w = new Float32Array(body.skinWeights.length), j = new Uint16Array(body.skinIndices.length);
  for (let v = 0; v < w.length; v += 4) {
    let s = 0;
    for (let k = 0; k < 4; k++) s += body.skinWeights[v + k];
    if (!(s > 0)) throw new Error(`${W}: vertex ${v / 4} has no skin weight`);
    let biggest = 0;
    for (let k = 0; k < 4; k++) {
      w[v + k] = body.skinWeights[v + k] / s;
      j[v + k] = w[v + k] > 0 ? body.skinIndices[v + k] : 0;
      if (w[v + k] > w[v + biggest]) biggest = k;
    }
    // the float32 sum closest to 1: the rounding left goes to the largest weight
    w[v + biggest] += 1 - (w[v] + w[v + 1] + w[v + 2] + w[v + 3]);
  }
  return { joints: j, weights: w };
}

/** Z-up world -> glTF Y-up, as a quaternion (x, y, z, w): Rx(-90 deg). */
const A_Q = [-Math.SQRT1_2, 0, 0, Math.SQRT1_2];

/** Writes the GLB; throws naming the value at fault. */
export function writeGlb(inp: GlbInput): Uint8Array {
  const { body, frames, fps, clips } = inp;
  if (frames.length === 0 || frames.length % FRAME_DIM !== 0) throw new Error(`${W}: frames length ${frames.length} is not a positive multiple of ${FRAME_DIM}`);
  if (!(fps > 0)) throw new Error(`${W}: fps ${fps} must be positive`);
  if (body.parents.length !== NUM_JOINTS) throw new Error(`${W}: body has ${body.parents.length} joints, expected ${NUM_JOINTS}`);
  const T = frames.length / FRAME_DIM;
  for (const c of clips) {
    if (!(Number.isInteger(c.start) && Number.isInteger(c.end) && 0 <= c.start && c.start < c.end && c.end <= T)) {
      throw new Error(`${W}: clip "${c.name}" frames [${c.start}, ${c.end}) outside [0, ${T})`);
    }
  }
  const J = body.restJoints, P = body.parents;
  const bin = new BinBuilder();

  // mesh
  const nVerts = body.positions.length / 3;
  const pos = bin.accessor(Float32Array.from(body.positions), 'VEC3', 3, { target: ARRAY_BUFFER, minMax: true });
  const nrm = bin.accessor(unitNormals(body.normals), 'VEC3', 3, { target: ARRAY_BUFFER });
  const skin = skinData(body);
  const jnt = bin.accessor(skin.joints, 'VEC4', 4, { target: ARRAY_BUFFER });
  const wgt = bin.accessor(skin.weights, 'VEC4', 4, { target: ARRAY_BUFFER });
  const idx = bin.accessor(nVerts <= 65535 ? Uint16Array.from(body.faces) : Uint32Array.from(body.faces), 'SCALAR', 1, { target: ELEMENT_ARRAY_BUFFER });
  // inverse bind matrices: translation by -J_j, column-major
  const ibm = new Float32Array(16 * NUM_JOINTS);
  for (let j = 0; j < NUM_JOINTS; j++) {
    const o = 16 * j;
    ibm[o] = 1; ibm[o + 5] = 1; ibm[o + 10] = 1; ibm[o + 15] = 1;
    ibm[o + 12] = 0 - J[3 * j]; ibm[o + 13] = 0 - J[3 * j + 1]; ibm[o + 14] = 0 - J[3 * j + 2]; // (no -0)
  }
  const ibmAcc = bin.accessor(ibm, 'MAT4', 16);

  // joints: node j = joint j; the mesh node comes after
  const nodes: Json[] = [];
  for (let j = 0; j < NUM_JOINTS; j++) {
    const p = P[j];
    const t = p < 0 ? [J[0], J[1], J[2]] : [J[3 * j] - J[3 * p], J[3 * j + 1] - J[3 * p + 1], J[3 * j + 2] - J[3 * p + 2]];
    const node: Json = { name: body.jointNames[j], translation: t };
    const kids: number[] = [];
    for (let c = j + 1; c < NUM_JOINTS; c++) if (P[c] === j) kids.push(c);
    if (kids.length) node.children = kids;
    nodes.push(node);
  }
  const meshNode = nodes.length;
  nodes.push({ name: 'body', mesh: 0, skin: 0 });

  // animation data: quaternions (x, y, z, w) per joint and frame, signs continuous
  const quats = new Float32Array(T * NUM_JOINTS * 4);
  const m = new Float64Array(9), q = new Float64Array(4);
  for (let t = 0; t < T; t++) {
    for (let j = 0; j < NUM_JOINTS; j++) {
      rot6dToMatrix(frames, t * FRAME_DIM + 6 * j, m, 0);
      matrixToQuat(m, 0, q, 0); // (w, x, y, z)
      let x = q[1], y = q[2], z = q[3], w = q[0];
      if (j === 0) { // A * q
        const [ax, , , aw] = A_Q;
        const nx = aw * x + ax * w, ny = aw * y - ax * z, nz = aw * z + ax * y, nw = aw * w - ax * x;
        x = nx; y = ny; z = nz; w = nw;
      }
      const n = Math.hypot(x, y, z, w);
      x /= n; y /= n; z /= n; w /= n;
      const o = 4 * (t * NUM_JOINTS + j);
      if (t > 0) {
        const p = o - 4 * NUM_JOINTS;
        if (x * quats[p] + y * quats[p + 1] + z * quats[p + 2] + w * quats[p + 3] < 0) { x = -x; y = -y; z = -z; w = -w; }
      }
      quats[o] = x; quats[o + 1] = y; quats[o + 2] = z; quats[o + 3] = w;
    }
  }
  const animations: Json[] = [];
  for (const c of clips) {
    const n = c.end - c.start;
    const times = new Float32Array(n);
    for (let i = 0; i < n; i++) times[i] = i / fps;
    const input = bin.accessor(times, 'SCALAR', 1, { minMax: true });
    const samplers: Json[] = [], channels: Json[] = [];
    for (let j = 0; j < NUM_JOINTS; j++) {
      const out = new Float32Array(4 * n);
      for (let i = 0; i < n; i++) out.set(quats.subarray(4 * ((c.start + i) * NUM_JOINTS + j), 4 * ((c.start + i) * NUM_JOINTS + j) + 4), 4 * i);
      samplers.push({ input, output: bin.accessor(out, 'VEC4', 4), interpolation: 'LINEAR' });
      channels.push({ sampler: samplers.length - 1, target: { node: j, path: 'rotation' } });
    }
    const tr = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      const o = (c.start + i) * FRAME_DIM + TRANS_OFFSET;
      const px = J[0] + frames[o], py = J[1] + frames[o + 1], pz = J[2] + frames[o + 2];
      tr[3 * i] = px; tr[3 * i + 1] = pz; tr[3 * i + 2] = -py; // A (J_0 + x)
    }
    samplers.push({ input, output: bin.accessor(tr, 'VEC3', 3), interpolation: 'LINEAR' });
    channels.push({ sampler: samplers.length - 1, target: { node: 0, path: 'translation' } });
    animations.push({ name: c.name, samplers, channels });
  }

  const buffer = bin.bytes();
  const gltf: Json = {
    asset: { version: '2.0', generator: inp.generator ?? 'MultiAct Web', copyright: `${body.name}: ${body.license}` },
    scene: 0,
    scenes: [{ name: inp.sceneName, nodes: [0, meshNode] }],
    nodes,
    meshes: [{ name: 'body', primitives: [{ attributes: { POSITION: pos, NORMAL: nrm, JOINTS_0: jnt, WEIGHTS_0: wgt }, indices: idx, material: 0 }] }],
    materials: [{ name: 'skin', pbrMetallicRoughness: { baseColorFactor: [0.8, 0.68, 0.6, 1], metallicFactor: 0, roughnessFactor: 0.8 } }],
    skins: [{ name: 'skeleton', inverseBindMatrices: ibmAcc, joints: Array.from({ length: NUM_JOINTS }, (_, j) => j), skeleton: 0 }],
    animations,
    accessors: bin.accessors,
    bufferViews: bin.views,
    buffers: [{ byteLength: buffer.byteLength }],
  };
  return packGlb(gltf, buffer);
}

function packGlb(gltf: Json, bin: Uint8Array): Uint8Array {
  let json = new TextEncoder().encode(JSON.stringify(gltf));
  const jpad = (4 - (json.byteLength % 4)) % 4;
  if (jpad) { const j2 = new Uint8Array(json.byteLength + jpad).fill(0x20); j2.set(json); json = j2; }
  const total = 12 + 8 + json.byteLength + 8 + bin.byteLength;
  const out = new Uint8Array(total);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, 0x46546c67, true); // 'glTF'
  dv.setUint32(4, 2, true);
  dv.setUint32(8, total, true);
  dv.setUint32(12, json.byteLength, true);
  dv.setUint32(16, 0x4e4f534a, true); // 'JSON'
  out.set(json, 20);
  const b = 20 + json.byteLength;
  dv.setUint32(b, bin.byteLength, true);
  dv.setUint32(b + 4, 0x004e4942, true); // 'BIN\0'
  out.set(bin, b + 8);
  return out;
}
