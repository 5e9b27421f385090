/**
 * NumPy .npy (format versions 1, 2, 3) and .npz (zip of .npy, stored or deflated) read and write.
 * Little-endian numeric dtypes in C order; unicode ('<U') and byte ('|S') strings are read too, and
 * unicode strings written ('<U').
 */
import { unzipSync, zipSync } from 'fflate';

export type NpyData =
  | Float32Array | Float64Array | Int32Array | BigInt64Array | Uint32Array | Uint8Array | Uint16Array;

export interface NpyArray {
  /** NumPy descr, e.g. '<f4'. Strings: '<U{n}' or '|S{n}'. */
  dtype: string;
  shape: number[];
  /** Numeric data (bool as Uint8Array 0/1); strings in `strings`, data then empty Uint8Array. */
  data: NpyData;
  strings?: string[];
}

const MAGIC = [0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59]; // \x93NUMPY

const CTORS: Record<string, { size: number; make: (b: ArrayBuffer) => NpyData }> = {
  '<f4': { size: 4, make: (b) => new Float32Array(b) },
  '<f8': { size: 8, make: (b) => new Float64Array(b) },
  '<i4': { size: 4, make: (b) => new Int32Array(b) },
  '<i8': { size: 8, make: (b) => new BigInt64Array(b) },
  '<u4': { size: 4, make: (b) => new Uint32Array(b) },
  '|u1': { size: 1, make: (b) => new Uint8Array(b) },
  '<u2': { size: 2, make: (b) => new Uint16Array(b) },
  '|b1': { size: 1, make: (b) => new Uint8Array(b) },
};

/** Copies bytes [off, off+n) into a fresh ArrayBuffer (aligned; also right for Node Buffers, whose slice is a view). */
function copyBytes(src: Uint8Array, off: number, n: number): ArrayBuffer {
  const out = new Uint8Array(n);
  out.set(src.subarray(off, off + n));
  return out.buffer;
}

/** Aliases numpy also writes for single-byte and native types. */
function normaliseDescr(d: string): string {
  if (d === '<u1' || d === '>u1' || d === '=u1') return '|u1';
  if (d === '<b1' || d === '=b1') return '|b1';
  if (d.startsWith('=')) return '<' + d.slice(1);
  return d;
}

/** Parses the Python-literal header dict numpy writes: {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), } */
function parseHeader(text: string, where: string): { descr: string; fortran: boolean; shape: number[] } {
  const descrM = /['"]descr['"]\s*:\s*(['"])([^'"]*)\1/.exec(text);
  const descrList = /['"]descr['"]\s*:\s*\[/.exec(text);
  if (descrList) throw new Error(`${where}: structured dtype arrays are not supported (header ${text.trim()})`);
  if (!descrM) throw new Error(`${where}: header has no 'descr' (${text.trim()})`);
  const fortM = /['"]fortran_order['"]\s*:\s*(True|False)/.exec(text);
  if (!fortM) throw new Error(`${where}: header has no 'fortran_order' (${text.trim()})`);
  const shapeM = /['"]shape['"]\s*:\s*\(([^)]*)\)/.exec(text);
  if (!shapeM) throw new Error(`${where}: header has no 'shape' (${text.trim()})`);
  const shape = shapeM[1].split(',').map((s) => s.trim()).filter((s) => s.length > 0).map((s) => {
    const n = Number(s.replace(/L$/, ''));
    if (!Number.isInteger(n) || n < 0) throw new Error(`${where}: bad shape entry "${s}" in ${shapeM[0]}`);
    return n;
  });
  return { descr: descrM[2], fortran: fortM[1] === 'True', shape };
}

function decodeStrings(raw: Uint8Array, descr: string, count: number, where: string): string[] {
  const m = /^([<|])([US])(\d+)$/.exec(descr)!;
  const n = Number(m[3]);
  const out: string[] = [];
  if (m[2] === 'U') {
    const dv = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
    for (let i = 0; i < count; i++) {
      let s = '';
      for (let k = 0; k < n; k++) {
        const cp = dv.getUint32((i * n + k) * 4, true);
        if (cp === 0) break;
        s += String.fromCodePoint(cp);
      }
      out.push(s);
    }
  } else {
    const dec = new TextDecoder('latin1');
    for (let i = 0; i < count; i++) {
      const b = raw.subarray(i * n, (i + 1) * n);
      let end = b.indexOf(0);
      if (end < 0) end = n;
      out.push(dec.decode(b.subarray(0, end)));
    }
  }
  if (out.length !== count) throw new Error(`${where}: decoded ${out.length} strings, expected ${count}`);
  return out;
}

/** Parses one .npy file. `name` is used in error messages. */
export function parseNpy(bytes: ArrayBuffer | Uint8Array, name = 'array'): NpyArray {
  const u8 = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  const where = `npy.parseNpy(${name})`;
  if (u8.byteLength < 10 || MAGIC.some((b, i) => u8[i] !== b)) throw new Error(`${where}: not a .npy file (bad magic)`);
  const major = u8[6];
  const dv = new DataView(u8.buffer, u8.byteOffset, u8.byteLength);
  let hlen: number, hstart: number;
  if (major === 1) { hlen = dv.getUint16(8, true); hstart = 10; }
  else if (major === 2 || major === 3) {
    if (u8.byteLength < 12) throw new Error(`${where}: truncated header`);
    hlen = dv.getUint32(8, true); hstart = 12;
  } else throw new Error(`${where}: unsupported .npy format version ${major}.${u8[7]}`);
  if (hstart + hlen > u8.byteLength) throw new Error(`${where}: header length ${hlen} exceeds ${u8.byteLength} bytes`);
  const text = new TextDecoder(major === 3 ? 'utf-8' : 'latin1').decode(u8.subarray(hstart, hstart + hlen));
  const { descr: rawDescr, fortran, shape } = parseHeader(text, where);
  const descr = normaliseDescr(rawDescr);
  if (fortran) throw new Error(`${where}: Fortran-order arrays are not supported; save with np.ascontiguousarray`);
  if (descr.includes('O')) throw new Error(`${where}: object arrays (dtype ${rawDescr}) are not supported; they need pickle`);
  const count = shape.reduce((a, b) => a * b, 1);
  const off = hstart + hlen;
  const strM = /^([<|])([US])(\d+)$/.exec(descr);
  if (strM) {
    const size = (strM[2] === 'U' ? 4 : 1) * Number(strM[3]);
    if (off + count * size > u8.byteLength) throw new Error(`${where}: data truncated (${u8.byteLength - off} of ${count * size} bytes)`);
    const strings = decodeStrings(u8.subarray(off, off + count * size), descr, count, where);
    return { dtype: descr, shape, data: new Uint8Array(0), strings };
  }
  const c = CTORS[descr];
  if (!c) {
    throw new Error(`${where}: unsupported dtype ${rawDescr}; supported: ${Object.keys(CTORS).join(', ')}`);
  }
  const nbytes = count * c.size;
  if (off + nbytes > u8.byteLength) {
    throw new Error(`${where}: data truncated (${u8.byteLength - off} of ${nbytes} bytes for shape (${shape.join(', ')}))`);
  }
  return { dtype: descr, shape, data: c.make(copyBytes(u8, off, nbytes)) };
}

function descrOf(a: NpyArray): string {
  const d = normaliseDescr(a.dtype);
  const ok: Record<string, (x: NpyData) => boolean> = {
    '<f4': (x) => x instanceof Float32Array, '<f8': (x) => x instanceof Float64Array,
    '<i4': (x) => x instanceof Int32Array, '<i8': (x) => x instanceof BigInt64Array,
    '<u4': (x) => x instanceof Uint32Array, '|u1': (x) => x instanceof Uint8Array,
    '<u2': (x) => x instanceof Uint16Array, '|b1': (x) => x instanceof Uint8Array,
  };
  const check = ok[d];
  if (!check) throw new Error(`npy.writeNpy: unsupported dtype ${a.dtype}`);
  if (!check(a.data)) throw new Error(`npy.writeNpy: data is a ${a.data.constructor.name}, not dtype ${a.dtype}`);
  return d;
}

/** Serialises an array as .npy format 1.0 (header padded so data starts on a 64-byte boundary). */
/** Unicode strings as '<U{n}' (UTF-32LE, zero-padded to the longest). */
function encodeStrings(strings: string[]): { descr: string; bytes: Uint8Array } {
  const cps = strings.map((s) => Array.from(s, (c) => c.codePointAt(0)!));
  const n = Math.max(1, ...cps.map((c) => c.length));
  const bytes = new Uint8Array(4 * n * strings.length);
  const dv = new DataView(bytes.buffer);
  cps.forEach((c, i) => c.forEach((cp, k) => dv.setUint32(4 * (i * n + k), cp, true)));
  return { descr: `<U${n}`, bytes };
}

export function writeNpy(a: NpyArray): Uint8Array {
  const str = a.strings ? encodeStrings(a.strings) : null;
  const descr = str ? str.descr : descrOf(a);
  const count = a.shape.reduce((x, y) => x * y, 1);
  const have = str ? a.strings!.length : a.data.length;
  if (count !== have) {
    throw new Error(`npy.writeNpy: shape (${a.shape.join(', ')}) holds ${count} values, data has ${have}`);
  }
  const shapeStr = a.shape.length === 1 ? `(${a.shape[0]},)` : `(${a.shape.join(', ')})`;
  let h = `{'descr': '${descr}', 'fortran_order': False, 'shape': ${shapeStr}, }`;
  const total = 10 + h.length + 1;
  h += ' '.repeat((64 - (total % 64)) % 64) + '\n';
  if (h.length > 65535) throw new Error(`npy.writeNpy: header of ${h.length} bytes too long`);
  const data = str ? str.bytes : new Uint8Array(a.data.buffer, a.data.byteOffset, a.data.byteLength);
  const out = new Uint8Array(10 + h.length + data.byteLength);
  out.set(MAGIC, 0);
  out[6] = 1; out[7] = 0;
  new DataView(out.buffer).setUint16(8, h.length, true);
  for (let i = 0; i < h.length; i++) out[10 + i] = h.charCodeAt(i);
  out.set(data, 10 + h.length);
  return out;
}

/**
 * Parses an .npz archive into arrays keyed by name (without '.npy').
 * `keys`, if given, limits decoding to those entries (others, e.g. object arrays, are skipped).
 */
export function parseNpz(bytes: ArrayBuffer | Uint8Array, keys?: readonly string[]): Map<string, NpyArray> {
  const u8 = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  let files: Record<string, Uint8Array>;
  try {
    files = unzipSync(u8, keys ? { filter: (f) => keys.includes(f.name.replace(/\.npy$/, '')) } : undefined);
  } catch (e) {
    throw new Error(`npy.parseNpz: not a readable zip archive (${(e as Error).message})`);
  }
  const out = new Map<string, NpyArray>();
  for (const [file, data] of Object.entries(files)) {
    if (!file.endsWith('.npy')) continue;
    const key = file.slice(0, -4);
    out.set(key, parseNpy(data, key));
  }
  return out;
}

/** Writes arrays as an .npz archive; `compress` deflates (np.savez_compressed), else stores (np.savez). */
export function writeNpz(arrays: Record<string, NpyArray> | Map<string, NpyArray>, compress = false): Uint8Array {
  const entries = arrays instanceof Map ? [...arrays.entries()] : Object.entries(arrays);
  const files: Record<string, [Uint8Array, { level: 0 | 6 }]> = {};
  for (const [k, a] of entries) files[`${k}.npy`] = [writeNpy(a), { level: compress ? 6 : 0 }];
  return zipSync(files);
}

/** Numeric npy data as float64 (ints, bigints and bools converted); throws on strings. */
export function npyToFloat64(a: NpyArray, where: string): Float64Array {
  if (a.strings) throw new Error(`${where}: expected a numeric array, got strings (${a.dtype})`);
  if (a.data instanceof BigInt64Array) return Float64Array.from(a.data, (x) => Number(x));
  return Float64Array.from(a.data as ArrayLike<number>);
}

/** Scalar (any shape with one element) as a number. */
export function npyScalar(a: NpyArray, where: string): number {
  const d = npyToFloat64(a, where);
  if (d.length !== 1) throw new Error(`${where}: expected a scalar, got shape (${a.shape.join(', ')})`);
  return d[0];
}
