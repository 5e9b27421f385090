/**
 * Seeded pseudo-random numbers for the latent noise of every model step.
 *
 * Generator: xoshiro128** (Blackman & Vigna) on four uint32 words, seeded from one uint32 seed
 * through splitmix32. Integer work uses only `Math.imul`, shifts and `>>> 0`, so the uint32
 * stream is bit-identical in every JavaScript engine.
 *
 * Normals: Box-Muller. `Math.log`, `Math.cos` and `Math.sin` are not required by ECMAScript to be
 * correctly rounded and do differ between engines in the last ulp, so this module evaluates log and
 * cos/sin itself with fixed polynomial series built only from +, -, *, / (which IEEE 754 rounds
 * exactly) and `Math.sqrt` (also correctly rounded). The result is rounded to float32. Hence the same
 * seed gives bit-identical noise in V8, SpiderMonkey and JavaScriptCore, in the page and in Node.
 *
 * What "same backend" then means for a share link: the noise is identical everywhere; the motion
 * frames are identical only where the model runs on the same onnxruntime-web build and execution
 * provider (WASM single-thread, WASM multi-thread and WebGPU use different kernels and may differ in
 * the last float32 bits, which the recurrent loop can amplify over many steps).
 */

const U32 = 4294967296; // 2^32

/** splitmix32 step: returns [next state, output]. */
function splitmix32(state: number): [number, number] {
  const s = (state + 0x9e3779b9) >>> 0;
  let z = s;
  z = Math.imul(z ^ (z >>> 16), 0x85ebca6b) >>> 0;
  z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
  z = (z ^ (z >>> 16)) >>> 0;
  return [s, z];
}

function rotl(x: number, k: number): number {
  return ((x << k) | (x >>> (32 - k))) >>> 0;
}

/** Hash of a seed and a stream index into a new uint32 seed (for alternatives, resampling). */
export function deriveSeed(seed: number, index: number): number {
  let h = (seed >>> 0) ^ Math.imul((index >>> 0) + 1, 0x9e3779b1);
  h = Math.imul(h ^ (h >>> 16), 0x7feb352d) >>> 0;
  h = Math.imul(h ^ (h >>> 15), 0x846ca68b) >>> 0;
  return (h ^ (h >>> 16)) >>> 0;
}

/** True when `s` is an integer in [0, 2^32). */
export function isSeed(s: unknown): s is number {
  return typeof s === 'number' && Number.isInteger(s) && s >= 0 && s < U32;
}

export class Rng {
  private s0: number;
  private s1: number;
  private s2: number;
  private s3: number;
  private spare: number | null = null;

  constructor(seed: number) {
    if (!isSeed(seed)) throw new RangeError(`rng: seed ${String(seed)} is not a uint32`);
    let st = seed >>> 0;
    let out: number;
    [st, out] = splitmix32(st); this.s0 = out;
    [st, out] = splitmix32(st); this.s1 = out;
    [st, out] = splitmix32(st); this.s2 = out;
    [st, out] = splitmix32(st); this.s3 = out;
    if ((this.s0 | this.s1 | this.s2 | this.s3) === 0) this.s0 = 1; // never all zero
  }

  /** Next uint32 of the xoshiro128** stream. */
  nextU32(): number {
    const result = Math.imul(rotl(Math.imul(this.s1, 5) >>> 0, 7), 9) >>> 0;
    const t = (this.s1 << 9) >>> 0;
    this.s2 = (this.s2 ^ this.s0) >>> 0;
    this.s3 = (this.s3 ^ this.s1) >>> 0;
    this.s1 = (this.s1 ^ this.s2) >>> 0;
    this.s0 = (this.s0 ^ this.s3) >>> 0;
    this.s2 = (this.s2 ^ t) >>> 0;
    this.s3 = rotl(this.s3, 11);
    return result;
  }

  /** Uniform in (0, 1): 53 random bits from two draws, never exactly 0 or 1. */
  nextOpen01(): number {
    const hi = this.nextU32() >>> 5; // 27 bits
    const lo = this.nextU32() >>> 6; // 26 bits
    return (hi * 67108864 + lo + 0.5) / 9007199254740992; // (k + 0.5) / 2^53
  }

  /** Standard normal (Box-Muller with engine-independent log/cos/sin). */
  nextNormal(): number {
    if (this.spare !== null) {
      const v = this.spare;
      this.spare = null;
      return v;
    }
    const u1 = this.nextOpen01();
    const u2 = this.nextOpen01();
    const r = Math.sqrt(-2 * detLog(u1));
    const [c, s] = detCosSin2Pi(u2);
    this.spare = r * s;
    return r * c;
  }

  /** Fills `out` with float32 standard normals and returns it. */
  fillNormal(out: Float32Array): Float32Array {
    for (let i = 0; i < out.length; i++) out[i] = this.nextNormal();
    return out;
  }
}

/** `n` float32 standard normals from `seed`. */
export function normals(seed: number, n: number): Float32Array {
  return new Rng(seed).fillNormal(new Float32Array(n));
}

/** A fresh random uint32 seed for "resample" and new chips (not reproducible by design). */
export function randomSeed(): number {
  const c = (globalThis as { crypto?: { getRandomValues?: (a: Uint32Array) => Uint32Array } }).crypto;
  if (c?.getRandomValues) return c.getRandomValues(new Uint32Array(1))[0];
  return Math.floor(Math.random() * U32) >>> 0;
}

const LN2 = 0.6931471805599453;

/**
 * Natural log of x in (0, 1] with +, -, *, / only (deterministic across engines).
 * x = m * 2^e with m in [sqrt(1/2), sqrt(2)), ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.172.
 * Exported for tests.
 */
export function detLog(x: number): number {
  if (!(x > 0) || !(x <= 1)) throw new RangeError(`rng: detLog argument ${x} outside (0, 1]`);
  let m = x;
  let e = 0;
  while (m < 0.7071067811865476) { m *= 2; e -= 1; } // exact scaling by powers of two
  const s = (m - 1) / (m + 1);
  const s2 = s * s;
  // 2 * sum_{k=0}^{13} s^(2k+1) / (2k+1): the remainder is below 1e-17 relative for |s| < 0.172.
  let term = s;
  let sum = 0;
  for (let k = 0; k < 14; k++) {
    sum += term / (2 * k + 1);
    term *= s2;
  }
  return e * LN2 + 2 * sum;
}

/** [cos(2 pi u), sin(2 pi u)] for u in [0, 1), deterministic across engines. Exported for tests. */
export function detCosSin2Pi(u: number): [number, number] {
  if (!(u >= 0) || !(u < 1)) throw new RangeError(`rng: detCosSin2Pi argument ${u} outside [0, 1)`);
  // Octant reduction: v = 8u in [0, 8), q = quadrant, f in [-0.5, 0.5) eighth-turns.
  const v = u * 8; // exact (power of two)
  const q = Math.floor((v + 1) / 2) % 4; // nearest multiple of a quarter turn
  const f = v - 2 * Math.floor((v + 1) / 2); // in [-1, 1): quarter-turn units * 2
  const a = f * 0.7853981633974483; // radians in [-pi/4, pi/4)
  const a2 = a * a;
  // Taylor series to a^17 / a^16: error < 1e-18 for |a| <= pi/4.
  let sn = 0;
  let cs = 0;
  let ts = a;
  let tc = 1;
  for (let k = 0; k < 9; k++) {
    sn += ts;
    cs += tc;
    ts *= -a2 / ((2 * k + 2) * (2 * k + 3));
    tc *= -a2 / ((2 * k + 1) * (2 * k + 2));
  }
  switch (q) {
    case 0: return [cs, sn];
    case 1: return [-sn, cs];
    case 2: return [-cs, -sn];
    default: return [sn, -cs];
  }
}
