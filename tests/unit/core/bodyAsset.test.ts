import { describe, expect, it } from 'vitest';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { bodyAssetBytes, tinyBody } from './tinyBody';

describe('parseBodyAsset', () => {
  it('round-trips every array of a body written by the contract', () => {
    const body = tinyBody(1, 30);
    const parsed = parseBodyAsset(bodyAssetBytes(body));
    expect(parsed.name).toBe(body.name);
    expect(parsed.jointNames).toEqual(body.jointNames);
    expect([...parsed.parents]).toEqual([...body.parents]);
    expect([...parsed.restJoints]).toEqual([...body.restJoints]);
    expect([...parsed.positions]).toEqual([...body.positions]);
    expect([...parsed.normals]).toEqual([...body.normals]);
    expect([...parsed.faces]).toEqual([...body.faces]);
    expect([...parsed.skinIndices]).toEqual([...body.skinIndices]);
    expect([...parsed.skinWeights]).toEqual([...body.skinWeights]);
    expect(parsed.posedirs).toBeUndefined();
    expect(parsed.license).toBe('CC0-1.0');
    expect(parsed.notice).toBe('test body');
  });

  it('reads optional posedirs and accepts an ArrayBuffer at an unaligned view', () => {
    const body = tinyBody(2, 6, true);
    const bytes = bodyAssetBytes(body);
    const shifted = new Uint8Array(bytes.byteLength + 1);
    shifted.set(bytes, 1);
    const parsed = parseBodyAsset(shifted.subarray(1));
    expect(parsed.posedirs!.length).toBe(6 * 3 * 459);
    expect([...parsed.posedirs!]).toEqual([...body.posedirs!]);
    expect(parseBodyAsset(bytes.slice().buffer).positions.length).toBe(18);
  });

  it('accepts a Node Buffer, whose slice() is a view of a shared pool', () => {
    const body = tinyBody(10, 12);
    const parsed = parseBodyAsset(Buffer.from(bodyAssetBytes(body)));
    expect([...parsed.positions]).toEqual([...body.positions]);
    expect([...parsed.faces]).toEqual([...body.faces]);
  });

  const bad: [string, (b: Uint8Array) => Uint8Array, RegExp][] = [
    ['bad magic', (b) => { const c = b.slice(); c[0] = 0x58; return c; }, /bad magic "XABD"/],
    ['version', (b) => { const c = b.slice(); new DataView(c.buffer).setUint32(4, 2, true); return c; }, /unsupported version 2/],
    ['truncated preamble', (b) => b.slice(0, 8), /too short/],
    ['header past end', (b) => { const c = b.slice(); new DataView(c.buffer).setUint32(8, 1e7, true); return c; }, /header length 10000000 exceeds/],
    ['truncated buffers', (b) => b.slice(0, b.byteLength - 8), /truncated/],
  ];
  for (const [what, mutate, re] of bad) {
    it(`rejects ${what}`, () => {
      expect(() => parseBodyAsset(mutate(bodyAssetBytes(tinyBody(3))))).toThrow(/bodyAsset\.parseBodyAsset/);
      expect(() => parseBodyAsset(mutate(bodyAssetBytes(tinyBody(3))))).toThrow(re);
    });
  }

  it('reads the optional appearance and variant_of, and names the field at fault', () => {
    const sha = 'c'.repeat(64);
    const parsed = parseBodyAsset(bodyAssetBytes(tinyBody(5), (h) => {
      h.appearance = { color: '#a9adb3', roughness: 0.88, metalness: 0 };
      h.variant_of = { file: 'body.bin', sha256: sha };
    }));
    expect(parsed.appearance).toEqual({ color: 0xa9adb3, roughness: 0.88, metalness: 0 });
    expect(parsed.variantOf).toEqual({ file: 'body.bin', sha256: sha });
    const plain = parseBodyAsset(bodyAssetBytes(tinyBody(5)));
    expect(plain.appearance).toBeUndefined();
    expect(plain.variantOf).toBeUndefined();
    expect(() => parseBodyAsset(bodyAssetBytes(tinyBody(5), (h) => { h.appearance = { color: 'grey', roughness: 0.5, metalness: 0 }; })))
      .toThrow(/bodyAsset\.parseBodyAsset: header\.appearance\.color = "grey" is not "#rrggbb"/);
    expect(() => parseBodyAsset(bodyAssetBytes(tinyBody(5), (h) => { h.appearance = { color: '#ffffff', roughness: 2, metalness: 0 }; })))
      .toThrow(/header\.appearance\.roughness = 2 is not a number in \[0, 1\]/);
    expect(() => parseBodyAsset(bodyAssetBytes(tinyBody(5), (h) => { h.variant_of = { file: 'body.bin', sha256: 'xyz' }; })))
      .toThrow(/header\.variant_of = .* is not \{file, sha256/);
  });

  it('rejects a shape that disagrees with num_vertices', () => {
    const bytes = bodyAssetBytes(tinyBody(4), (h) => { h.num_vertices = 21; });
    expect(() => parseBodyAsset(bytes)).toThrow(/buffer positions has shape \[20,3\], expected \[21,3\]/);
  });

  it('rejects a byte_length that disagrees with the shape and a wrong dtype', () => {
    const body = tinyBody(5);
    const b1 = bodyAssetBytes(body, (h) => { h.buffers = { faces: { offset: 0, byte_length: 4, dtype: 'uint32', shape: [18, 3] } }; });
    expect(() => parseBodyAsset(b1)).toThrow(/faces byte_length 4/);
    const b2 = bodyAssetBytes(body, (h) => { h.buffers = { faces: { offset: 0, byte_length: 216, dtype: 'int32', shape: [18, 3] } }; });
    expect(() => parseBodyAsset(b2)).toThrow(/faces has dtype "int32", expected uint32/);
  });

  it('rejects weights that do not sum to 1', () => {
    const body = tinyBody(6);
    body.skinWeights[4 * 7] += 0.25;
    expect(() => parseBodyAsset(bodyAssetBytes(body))).toThrow(/skin weights of vertex 7 sum to 1\.2499/);
  });

  it('rejects out-of-range skin and face indices', () => {
    const b1 = tinyBody(7);
    b1.skinIndices[9] = 52;
    expect(() => parseBodyAsset(bodyAssetBytes(b1))).toThrow(/skinIndices\[9\] = 52 >= joint count 52/);
    const b2 = tinyBody(7);
    b2.faces[4] = 20;
    expect(() => parseBodyAsset(bodyAssetBytes(b2))).toThrow(/faces\[4\] = 20 >= vertex count 20/);
  });

  it('rejects a wrong joint count or parents', () => {
    const b1 = bodyAssetBytes(tinyBody(8), (h) => { h.parents = (h.parents as number[]).slice(0, 24); });
    expect(() => parseBodyAsset(b1)).toThrow(/expected 52 joints, got 24/);
    const b2 = bodyAssetBytes(tinyBody(8), (h) => { (h.parents as number[])[18] = 15; });
    expect(() => parseBodyAsset(b2)).toThrow(/parent of joint 18 \(left_elbow\) is 15, SMPL-H has 16/);
    const b3 = bodyAssetBytes(tinyBody(8), (h) => { h.joint_names = (h.joint_names as string[]).slice(1); });
    expect(() => parseBodyAsset(b3)).toThrow(/joint_names must be 52 strings, got 51/);
    const b4 = bodyAssetBytes(tinyBody(8), (h) => { (h.rest_joints as number[][])[3] = [0, 1]; });
    expect(() => parseBodyAsset(b4)).toThrow(/rest_joints\[3\]/);
  });

  it('rejects a header that is not the body format', () => {
    const b1 = bodyAssetBytes(tinyBody(9), (h) => { h.format = 'glb'; });
    expect(() => parseBodyAsset(b1)).toThrow(/header\.format "glb"/);
    const b2 = bodyAssetBytes(tinyBody(9), (h) => { h.influences = 8; });
    expect(() => parseBodyAsset(b2)).toThrow(/influences 8, expected 4/);
    const b3 = bodyAssetBytes(tinyBody(9), (h) => { delete h.license; });
    expect(() => parseBodyAsset(b3)).toThrow(/license is missing/);
  });
});
