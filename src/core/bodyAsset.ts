/**
 * Parser for the body asset `public/models/body.bin` (docs/contracts.md):
 * "MABD", uint32 version = 1, uint32 header length H, H bytes of JSON header, data block.
 * Buffer offsets in the header are relative to the data block.
 */
import { type Body, type BodyAppearance, INFLUENCES, POSEDIRS_FEATURES, validateBody } from './body';
import { NUM_JOINTS, assertSmplhParents } from './skeleton';

const W = 'bodyAsset.parseBodyAsset';
export const BODY_MAGIC = 'MABD';
export const BODY_VERSION = 1;

type DType = 'float32' | 'uint32' | 'uint16';
const ITEM: Record<DType, number> = { float32: 4, uint32: 4, uint16: 2 };

interface BufferSpec { offset: number; byte_length: number; dtype: string; shape: number[] }

/** Copies bytes [off, off+n) into a fresh ArrayBuffer (aligned; also right for Node Buffers, whose slice is a view). */
function copyBytes(src: Uint8Array, off: number, n: number): ArrayBuffer {
  const out = new Uint8Array(n);
  out.set(src.subarray(off, off + n));
  return out.buffer;
}

function isObject(v: unknown): v is Record<string, unknown> {
  return typeof v === 'object' && v !== null && !Array.isArray(v);
}

function readBuffer(
  buffers: Record<string, unknown>, name: string, dtype: DType, shape: number[],
  data: Uint8Array,
): ArrayBuffer {
  const spec = buffers[name];
  if (!isObject(spec)) throw new Error(`${W}: header.buffers.${name} is missing`);
  const s = spec as unknown as BufferSpec;
  if (s.dtype !== dtype) throw new Error(`${W}: buffer ${name} has dtype ${JSON.stringify(s.dtype)}, expected ${dtype}`);
  if (!Array.isArray(s.shape) || s.shape.length !== shape.length || s.shape.some((d, i) => d !== shape[i])) {
    throw new Error(`${W}: buffer ${name} has shape ${JSON.stringify(s.shape)}, expected [${shape.join(',')}]`);
  }
  const count = shape.reduce((a, b) => a * b, 1);
  const bytes = count * ITEM[dtype];
  if (s.byte_length !== bytes) {
    throw new Error(`${W}: buffer ${name} byte_length ${s.byte_length}, shape [${shape.join(',')}] needs ${bytes}`);
  }
  if (!Number.isInteger(s.offset) || s.offset < 0) throw new Error(`${W}: buffer ${name} has bad offset ${s.offset}`);
  if (s.offset + bytes > data.byteLength) {
    throw new Error(
      `${W}: buffer ${name} [${s.offset}, ${s.offset + bytes}) is truncated: data block has ${data.byteLength} bytes`,
    );
  }
  // Copy: the slice is aligned and detached from the file buffer.
  return copyBytes(data, s.offset, bytes);
}

function posInt(v: unknown, key: string): number {
  if (typeof v !== 'number' || !Number.isInteger(v) || v <= 0) {
    throw new Error(`${W}: header.${key} = ${JSON.stringify(v)} is not a positive integer`);
  }
  return v;
}

/** header.appearance {color: "#rrggbb", roughness, metalness in [0, 1]}, when present. */
function appearanceOf(v: unknown): BodyAppearance | undefined {
  if (v === undefined) return undefined;
  if (!isObject(v)) throw new Error(`${W}: header.appearance = ${JSON.stringify(v)} is not an object`);
  const color = v.color;
  if (typeof color !== 'string' || !/^#[0-9a-fA-F]{6}$/.test(color)) {
    throw new Error(`${W}: header.appearance.color = ${JSON.stringify(color)} is not "#rrggbb"`);
  }
  const unitNumber = (key: 'roughness' | 'metalness'): number => {
    const x = v[key];
    if (typeof x !== 'number' || !(x >= 0 && x <= 1)) throw new Error(`${W}: header.appearance.${key} = ${JSON.stringify(x)} is not a number in [0, 1]`);
    return x;
  };
  return { color: parseInt(color.slice(1), 16), roughness: unitNumber('roughness'), metalness: unitNumber('metalness') };
}

/** header.variant_of {file, sha256 (64 hex)}, when present. */
function variantOf(v: unknown): { file: string; sha256: string } | undefined {
  if (v === undefined) return undefined;
  if (!isObject(v) || typeof v.file !== 'string' || !v.file || typeof v.sha256 !== 'string' || !/^[0-9a-f]{64}$/.test(v.sha256)) {
    throw new Error(`${W}: header.variant_of = ${JSON.stringify(v)} is not {file, sha256 (64 lowercase hex)}`);
  }
  return { file: v.file, sha256: v.sha256 };
}

/** Parses body.bin bytes into a validated Body; throws an error naming the field at fault. */
export function parseBodyAsset(bytes: ArrayBuffer | Uint8Array): Body {
  const u8 = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  if (u8.byteLength < 12) throw new Error(`${W}: ${u8.byteLength} bytes is too short for the 12-byte preamble`);
  const magic = String.fromCharCode(u8[0], u8[1], u8[2], u8[3]);
  if (magic !== BODY_MAGIC) throw new Error(`${W}: bad magic ${JSON.stringify(magic)}, expected "${BODY_MAGIC}"`);
  const dv = new DataView(u8.buffer, u8.byteOffset, u8.byteLength);
  const version = dv.getUint32(4, true);
  if (version !== BODY_VERSION) throw new Error(`${W}: unsupported version ${version}, expected ${BODY_VERSION}`);
  const H = dv.getUint32(8, true);
  if (12 + H > u8.byteLength) throw new Error(`${W}: header length ${H} exceeds file size ${u8.byteLength}`);
  let header: unknown;
  try {
    header = JSON.parse(new TextDecoder('utf-8', { fatal: true }).decode(u8.subarray(12, 12 + H)));
  } catch (e) {
    throw new Error(`${W}: header is not valid UTF-8 JSON (${(e as Error).message})`);
  }
  if (!isObject(header)) throw new Error(`${W}: header is not a JSON object`);
  if (header.format !== 'multiact-body') throw new Error(`${W}: header.format ${JSON.stringify(header.format)}, expected "multiact-body"`);
  if (header.version !== BODY_VERSION) throw new Error(`${W}: header.version ${JSON.stringify(header.version)}, expected ${BODY_VERSION}`);

  const names = header.joint_names;
  if (!Array.isArray(names) || names.length !== NUM_JOINTS || names.some((n) => typeof n !== 'string')) {
    throw new Error(`${W}: header.joint_names must be ${NUM_JOINTS} strings, got ${Array.isArray(names) ? names.length : typeof names}`);
  }
  const parents = header.parents;
  if (!Array.isArray(parents)) throw new Error(`${W}: header.parents is missing`);
  assertSmplhParents(parents as number[], `${W}: header.parents`);
  const rj = header.rest_joints;
  if (!Array.isArray(rj) || rj.length !== NUM_JOINTS) {
    throw new Error(`${W}: header.rest_joints must be ${NUM_JOINTS} [x,y,z] rows, got ${Array.isArray(rj) ? rj.length : typeof rj}`);
  }
  const restJoints = new Float32Array(3 * NUM_JOINTS);
  rj.forEach((row: unknown, j: number) => {
    if (!Array.isArray(row) || row.length !== 3 || row.some((x) => typeof x !== 'number' || !Number.isFinite(x))) {
      throw new Error(`${W}: header.rest_joints[${j}] = ${JSON.stringify(row)} is not 3 finite numbers`);
    }
    restJoints.set(row as number[], 3 * j);
  });
  const N = posInt(header.num_vertices, 'num_vertices');
  const F = posInt(header.num_faces, 'num_faces');
  if (header.influences !== INFLUENCES) {
    throw new Error(`${W}: header.influences ${JSON.stringify(header.influences)}, expected ${INFLUENCES}`);
  }
  if (header.units !== undefined && header.units !== 'm') throw new Error(`${W}: header.units ${JSON.stringify(header.units)}, expected "m"`);
  if (header.up !== undefined && header.up !== '+Y') throw new Error(`${W}: header.up ${JSON.stringify(header.up)}, expected "+Y"`);
  if (header.forward !== undefined && header.forward !== '+Z') {
    throw new Error(`${W}: header.forward ${JSON.stringify(header.forward)}, expected "+Z"`);
  }
  if (typeof header.license !== 'string' || header.license.length === 0) {
    throw new Error(`${W}: header.license is missing`);
  }
  const buffers = header.buffers;
  if (!isObject(buffers)) throw new Error(`${W}: header.buffers is missing`);
  const data = u8.subarray(12 + H);

  const body: Body = {
    name: typeof header.name === 'string' ? header.name : 'body',
    jointNames: names as string[],
    parents: Int32Array.from(parents as number[]),
    restJoints,
    positions: new Float32Array(readBuffer(buffers, 'positions', 'float32', [N, 3], data)),
    normals: new Float32Array(readBuffer(buffers, 'normals', 'float32', [N, 3], data)),
    faces: new Uint32Array(readBuffer(buffers, 'faces', 'uint32', [F, 3], data)),
    skinIndices: new Uint16Array(readBuffer(buffers, 'skin_indices', 'uint16', [N, INFLUENCES], data)),
    skinWeights: new Float32Array(readBuffer(buffers, 'skin_weights', 'float32', [N, INFLUENCES], data)),
    license: header.license,
    notice: typeof header.notice === 'string' ? header.notice : '',
  };
  const appearance = appearanceOf(header.appearance);
  if (appearance) body.appearance = appearance;
  const variant = variantOf(header.variant_of);
  if (variant) body.variantOf = variant;
  if (buffers.posedirs !== undefined) {
    body.posedirs = new Float32Array(readBuffer(buffers, 'posedirs', 'float32', [N * 3, POSEDIRS_FEATURES], data));
  }
  for (let i = 0; i < body.positions.length; i++) {
    if (!Number.isFinite(body.positions[i])) throw new Error(`${W}: positions[${i}] = ${body.positions[i]} is not finite`);
  }
  validateBody(body, W);
  return body;
}
