/** Test helper: small random bodies and their body.bin bytes, built by hand from the contract. */
import type { Body } from '../../../src/core/body';
import { JOINT_NAMES, PARENTS } from '../../../src/core/skeleton';

/** Deterministic PRNG (mulberry32) so failures reproduce. */
export function prng(seed: number): () => number {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

export function randomRestJoints(rand: () => number, rootAtOrigin = true): Float32Array {
  const J = new Float32Array(52 * 3);
  for (let j = 0; j < 52; j++) {
    const p = PARENTS[j];
    for (let c = 0; c < 3; c++) {
      J[3 * j + c] = p < 0 ? (rootAtOrigin ? 0 : rand() - 0.5) : J[3 * p + c] + (rand() - 0.5) * 0.3;
    }
  }
  return J;
}

export function tinyBody(seed: number, N = 20, withPosedirs = false): Body {
  const rand = prng(seed);
  const positions = new Float32Array(3 * N).map(() => (rand() - 0.5) * 1.5);
  const normals = new Float32Array(3 * N);
  for (let v = 0; v < N; v++) normals[3 * v + 1] = 1;
  const F = N - 2;
  const faces = new Uint32Array(3 * F);
  for (let f = 0; f < F; f++) faces.set([0, f + 1, f + 2], 3 * f);
  const skinIndices = new Uint16Array(4 * N);
  const skinWeights = new Float32Array(4 * N);
  for (let v = 0; v < N; v++) {
    let s = 0;
    for (let k = 0; k < 4; k++) {
      skinIndices[4 * v + k] = Math.floor(rand() * 52);
      skinWeights[4 * v + k] = rand() + 0.05;
      s += skinWeights[4 * v + k];
    }
    for (let k = 0; k < 4; k++) skinWeights[4 * v + k] /= s;
  }
  const body: Body = {
    name: `tiny-${seed}`, jointNames: [...JOINT_NAMES], parents: Int32Array.from(PARENTS),
    restJoints: randomRestJoints(rand), positions, normals, faces, skinIndices, skinWeights,
    license: 'CC0-1.0', notice: 'test body',
  };
  if (withPosedirs) body.posedirs = new Float32Array(3 * N * 459).map(() => (rand() - 0.5) * 0.02);
  return body;
}

type Header = Record<string, unknown>;

/** Serialises a Body as body.bin; `edit` may change the header before it is written. */
export function bodyAssetBytes(body: Body, edit?: (h: Header, bufs: Record<string, Uint8Array>) => void): Uint8Array {
  const N = body.positions.length / 3, F = body.faces.length / 3;
  const bufs: Record<string, Uint8Array> = {
    positions: new Uint8Array(body.positions.buffer.slice(0)),
    normals: new Uint8Array(body.normals.buffer.slice(0)),
    faces: new Uint8Array(body.faces.buffer.slice(0)),
    skin_indices: new Uint8Array(body.skinIndices.buffer.slice(0)),
    skin_weights: new Uint8Array(body.skinWeights.buffer.slice(0)),
  };
  const meta: Record<string, [string, number[]]> = {
    positions: ['float32', [N, 3]], normals: ['float32', [N, 3]], faces: ['uint32', [F, 3]],
    skin_indices: ['uint16', [N, 4]], skin_weights: ['float32', [N, 4]],
  };
  if (body.posedirs) {
    bufs.posedirs = new Uint8Array(body.posedirs.buffer.slice(0));
    meta.posedirs = ['float32', [N * 3, 459]];
  }
  const rest: number[][] = [];
  for (let j = 0; j < 52; j++) rest.push([...body.restJoints.subarray(3 * j, 3 * j + 3)]);
  const header: Header = {
    format: 'multiact-body', version: 1, name: body.name, joint_names: body.jointNames,
    parents: [...body.parents], rest_joints: rest, num_vertices: N, num_faces: F, influences: 4,
    units: 'm', up: '+Y', forward: '+Z', buffers: {}, license: body.license, notice: body.notice,
  };
  if (edit) edit(header, bufs);
  let offset = 0;
  const order = Object.keys(bufs);
  const specs: Record<string, unknown> = {};
  for (const k of order) {
    const [dtype, shape] = meta[k] ?? ['float32', [bufs[k].byteLength / 4]];
    specs[k] = { offset, byte_length: bufs[k].byteLength, dtype, shape };
    offset += Math.ceil(bufs[k].byteLength / 4) * 4;
  }
  header.buffers = { ...specs, ...(header.buffers as object) };
  let json = JSON.stringify(header);
  json += ' '.repeat((4 - (json.length % 4)) % 4);
  const hb = new TextEncoder().encode(json);
  const out = new Uint8Array(12 + hb.byteLength + offset);
  out.set([0x4d, 0x41, 0x42, 0x44], 0);
  const dv = new DataView(out.buffer);
  dv.setUint32(4, 1, true);
  dv.setUint32(8, hb.byteLength, true);
  out.set(hb, 12);
  offset = 0;
  for (const k of order) { out.set(bufs[k], 12 + hb.byteLength + offset); offset += Math.ceil(bufs[k].byteLength / 4) * 4; }
  return out;
}
