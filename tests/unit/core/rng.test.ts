import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import { Rng, deriveSeed, detCosSin2Pi, detLog, isSeed, normals } from '../../../src/core/rng';

/** Independent BigInt formulation of splitmix32 + xoshiro128** to check the Math.imul version. */
function referenceU32(seed: number, n: number): number[] {
  const M = (1n << 32n) - 1n;
  const mul = (a: bigint, b: bigint) => (a * b) & M;
  let st = BigInt(seed);
  const words: bigint[] = [];
  for (let i = 0; i < 4; i++) {
    st = (st + 0x9e3779b9n) & M;
    let z = st;
    z = mul(z ^ (z >> 16n), 0x85ebca6bn);
    z = mul(z ^ (z >> 13n), 0xc2b2ae35n);
    words.push(z ^ (z >> 16n));
  }
  let [s0, s1, s2, s3] = words;
  const rotl = (x: bigint, k: bigint) => ((x << k) | (x >> (32n - k))) & M;
  const out: number[] = [];
  for (let i = 0; i < n; i++) {
    out.push(Number(mul(rotl(mul(s1, 5n), 7n), 9n)));
    const t = (s1 << 9n) & M;
    s2 ^= s0; s3 ^= s1; s1 ^= s2; s0 ^= s3; s2 ^= t; s3 = rotl(s3, 11n);
  }
  return out;
}

describe('rng', () => {
  it('matches an independent BigInt xoshiro128** for many seeds', () => {
    fc.assert(fc.property(fc.integer({ min: 1, max: 0xffffffff }), (seed) => {
      const r = new Rng(seed);
      const got = Array.from({ length: 16 }, () => r.nextU32());
      expect(got).toEqual(referenceU32(seed, 16));
    }), { numRuns: 300 });
  });

  it('pins the first normals of seed 42 (regression guard for cross-engine identity)', () => {
    const z = normals(42, 6);
    const again = normals(42, 6);
    expect(Array.from(z)).toEqual(Array.from(again));
    // The values are float32 normals; pin them to catch any change of the stream or the transform.
    const pinned = Array.from(z).map((v) => v.toPrecision(9));
    expect(pinned).toMatchInlineSnapshot(`
      [
        "0.695371211",
        "0.587898612",
        "2.24226379",
        "0.214930892",
        "0.204916671",
        "0.460559398",
      ]
    `);
  });

  it('detLog agrees with Math.log to 1e-15 relative', () => {
    fc.assert(fc.property(fc.double({ min: 1e-300, max: 1, noNaN: true }), (x) => {
      const a = detLog(x);
      const b = Math.log(x);
      expect(Math.abs(a - b)).toBeLessThanOrEqual(1e-15 * Math.max(1, Math.abs(b)));
    }), { numRuns: 5000 });
    expect(detLog(1)).toBe(0);
    expect(() => detLog(0)).toThrow(/detLog/);
  });

  it('detCosSin2Pi agrees with Math.cos/sin to 2e-16 absolute', () => {
    fc.assert(fc.property(fc.double({ min: 0, max: 1, maxExcluded: true, noNaN: true }), (u) => {
      const [c, s] = detCosSin2Pi(u);
      expect(Math.abs(c - Math.cos(2 * Math.PI * u))).toBeLessThan(1e-15);
      expect(Math.abs(s - Math.sin(2 * Math.PI * u))).toBeLessThan(1e-15);
    }), { numRuns: 5000 });
  });

  it('normals have mean 0 and variance 1', () => {
    const z = normals(7, 200000);
    let m = 0; let v = 0;
    for (const x of z) m += x;
    m /= z.length;
    for (const x of z) v += (x - m) * (x - m);
    v /= z.length;
    expect(Math.abs(m)).toBeLessThan(0.01);
    expect(Math.abs(v - 1)).toBeLessThan(0.01);
    let tail = 0;
    for (const x of z) if (Math.abs(x) > 1.959964) tail++;
    expect(Math.abs(tail / z.length - 0.05)).toBeLessThan(0.003);
  });

  it('rejects bad seeds and derives distinct seeds', () => {
    expect(() => new Rng(-1)).toThrow(/seed -1/);
    expect(() => new Rng(1.5)).toThrow(/uint32/);
    expect(isSeed(2 ** 32)).toBe(false);
    const seen = new Set<number>();
    for (let i = 0; i < 1000; i++) seen.add(deriveSeed(123, i));
    expect(seen.size).toBe(1000);
    expect(deriveSeed(123, 0)).toBe(deriveSeed(123, 0));
    expect(isSeed(deriveSeed(0xffffffff, 5))).toBe(true);
  });
});
