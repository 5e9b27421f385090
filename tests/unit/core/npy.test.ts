import { describe, expect, it } from 'vitest';
import { type NpyArray, parseNpy, parseNpz, writeNpy, writeNpz } from '../../../src/core/npy';

// Written by numpy 2.4: np.savez(poses=f4 (2,66) arange*1e-2, trans=f8 (2,3), mocap_frame_rate=60.0,
// gender='male' (<U4), ids=i8 [1,-2,3], flags=[True,False], u=u2 [[7,8]]) -- zip64 local headers.
const NUMPY_SAVEZ = 'UEsDBC0AAAAAAAAAIQC8+gzo//////////8JABQAcG9zZXMubnB5AQAQAJACAAAAAAAAkAIAAAAAAACTTlVNUFkBAHYAeydkZXNjcic6ICc8ZjQnLCAnZm9ydHJhbl9vcmRlcic6IEZhbHNlLCAnc2hhcGUnOiAoMiwgNjYpLCB9ICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgCgAAAAAK1yM8CtejPI/C9TwK1yM9zMxMPY/CdT0pXI89CtejPetRuD3MzMw9rkfhPY/C9T24HgU+KVwPPpmZGT4K1yM+exQuPutROD5cj0I+zMxMPj0KVz6uR2E+HoVrPo/CdT4AAIA+uB6FPnA9ij4pXI8+4XqUPpmZmT5SuJ4+CtejPsL1qD57FK4+MzOzPutRuD6kcL0+XI/CPhSuxz7MzMw+hevRPj0K1z71KNw+rkfhPmZm5j4ehes+16PwPo/C9T5H4fo+AAAAP1yPAj+4HgU/FK4HP3A9Cj/NzAw/KVwPP4XrET/hehQ/PQoXP5mZGT/2KBw/UrgeP65HIT8K1yM/ZmYmP8L1KD8ehSs/exQuP9ejMD8zMzM/j8I1P+tROD9H4To/pHA9PwAAQD9cj0I/uB5FPxSuRz9wPUo/zMxMPylcTz+F61E/4XpUPz0KVz+ZmVk/9ShcP1K4Xj+uR2E/CtdjP2ZmZj/C9Wg/HoVrP3sUbj/Xo3A/MzNzP4/CdT/rUXg/R+F6P6NwfT8AAIA/rkeBP1yPgj8K14M/uB6FP2Zmhj8Uroc/wvWIP3A9ij8fhYs/zcyMP3sUjj8pXI8/16OQP4XrkT8zM5M/4XqUP4/ClT89Cpc/61GYP5mZmT9H4Zo/9iicP6RwnT9SuJ4/AACgP65HoT9cj6I/CtejP7gepT9mZqY/FK6nP1BLAwQtAAAAAAAAACEADWyew///////////CQAUAHRyYW5zLm5weQEAEACwAAAAAAAAALAAAAAAAAAAk05VTVBZAQB2AHsnZGVzY3InOiAnPGY4JywgJ2ZvcnRyYW5fb3JkZXInOiBGYWxzZSwgJ3NoYXBlJzogKDIsIDMpLCB9ICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgIAqamZmZmZm5P5qZmZmZmck/MzMzMzMz0z+amZmZmZnZPwAAAAAAAOA/MzMzMzMz4z9QSwMELQAAAAAAAAAhALoTrJn//////////xQAFABtb2NhcF9mcmFtZV9yYXRlLm5weQEAEACIAAAAAAAAAIgAAAAAAAAAk05VTVBZAQB2AHsnZGVzY3InOiAnPGY4JywgJ2ZvcnRyYW5fb3JkZXInOiBGYWxzZSwgJ3NoYXBlJzogKCksIH0gICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgIAoAAAAAAABOQFBLAwQtAAAAAAAAACEAmVNdBf//////////CgAUAGdlbmRlci5ucHkBABAAkAAAAAAAAACQAAAAAAAAAJNOVU1QWQEAdgB7J2Rlc2NyJzogJzxVNCcsICdmb3J0cmFuX29yZGVyJzogRmFsc2UsICdzaGFwZSc6ICgpLCB9ICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAKbQAAAGEAAABsAAAAZQAAAFBLAwQtAAAAAAAAACEAdKjzMP//////////BwAUAGlkcy5ucHkBABAAmAAAAAAAAACYAAAAAAAAAJNOVU1QWQEAdgB7J2Rlc2NyJzogJzxpOCcsICdmb3J0cmFuX29yZGVyJzogRmFsc2UsICdzaGFwZSc6ICgzLCksIH0gICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAKAQAAAAAAAAD+/////////wMAAAAAAAAAUEsDBC0AAAAAAAAAIQDuGbtd//////////8JABQAZmxhZ3MubnB5AQAQAIIAAAAAAAAAggAAAAAAAACTTlVNUFkBAHYAeydkZXNjcic6ICd8YjEnLCAnZm9ydHJhbl9vcmRlcic6IEZhbHNlLCAnc2hhcGUnOiAoMiwpLCB9ICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgCgEAUEsDBC0AAAAAAAAAIQBqsobI//////////8FABQAdS5ucHkBABAAhAAAAAAAAACEAAAAAAAAAJNOVU1QWQEAdgB7J2Rlc2NyJzogJzx1MicsICdmb3J0cmFuX29yZGVyJzogRmFsc2UsICdzaGFwZSc6ICgxLCAyKSwgfSAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAgICAKBwAIAFBLAQItAy0AAAAAAAAAIQC8+gzokAIAAJACAAAJAAAAAAAAAAAAAACAAQAAAABwb3Nlcy5ucHlQSwECLQMtAAAAAAAAACEADWyew7AAAACwAAAACQAAAAAAAAAAAAAAgAHLAgAAdHJhbnMubnB5UEsBAi0DLQAAAAAAAAAhALoTrJmIAAAAiAAAABQAAAAAAAAAAAAAAIABtgMAAG1vY2FwX2ZyYW1lX3JhdGUubnB5UEsBAi0DLQAAAAAAAAAhAJlTXQWQAAAAkAAAAAoAAAAAAAAAAAAAAIABhAQAAGdlbmRlci5ucHlQSwECLQMtAAAAAAAAACEAdKjzMJgAAACYAAAABwAAAAAAAAAAAAAAgAFQBQAAaWRzLm5weVBLAQItAy0AAAAAAAAAIQDuGbtdggAAAIIAAAAJAAAAAAAAAAAAAACAASEGAABmbGFncy5ucHlQSwECLQMtAAAAAAAAACEAarKGyIQAAACEAAAABQAAAAAAAAAAAAAAgAHeBgAAdS5ucHlQSwUGAAAAAAcABwCHAQAAmQcAAAAA';
// np.savez_compressed(poses=f8 (2,156) arange*1e-3, trans, mocap_framerate=120.0, gender=b'female' (|S6)).
const NUMPY_SAVEZ_COMPRESSED = 'UEsDBC0AAAAIAAAAIQDf6MBg//////////8JABQAcG9zZXMubnB5AQAQAEAKAAAAAAAALAUAAAAAAACdlvlvVFUcxWtDCGkao4hYq+KIyJRQQ6pBFNGjoigiWEQJGoKttrUq0jqtWKFUERE3VCggImA3ulFKO92m0232fXkLpjGEEGJcqiIiVsWK8d37zl/g+6WZ6Z177/eczzkz1SueWp779GUpG1M2WwsKy563WRdarIuK7rRmW6xFJbZyW/6GZ0tsBYXi/SX568sKjffLivNLC43XWbdlW3Lm3zEn27LF8j+ftBQ+/7Sc15Y/lwvzbx7+rnppsLy6mK9LsXla+8NnNpXz/Qq8MTY7Z0pbJf//FhadfnznZxve5rp34Fyanjp3x7tc/x4Wdoc2Dn/5AT/3ERwztv+00vExP/8pDvosHbbiXdxnN05elB/kfntw3bxTsyZv3ct99+GZgrvFSu6/Hwc+lw/POYCvE3+u+ubIFzzvIK6dtPryW+2HeO5hrLlLLuT5NXhswfv3531bw3vU4ueVYmUt71OHD9d/P9Fyvo73qsfcHdONI+p5vwZEax/qvXCpgfc8gpeNW2VMauR9G5E2Wl96T1oT792EVnHsFc28fzMeFcumt3COFvworn19K+dphbidMvMo5zqKOWs/8YxntXG+NoSNVZnzjnHOY3hx19lKzG/nvO0wNjOOPs65j+NJQxxjVM7fgQbjdqP1HdShA79fOlExNruTenTiQSlAJ3XpxJ4MeRD1scPczk6d7LhdPl3UqwvbXBFDoS7q1gXdmN64C/Xrxs1yYTd17EZZsRigh3r2wDueZUzcQ117cZW5IfXthdwt1Eud+2A/dK4psKyPevchVR7cR90deMIUhvo7UCeOPeGgD/34TSxb008/+vGAkP9kP31xYreQd52T/jhxZpMYxEmfBpAjBR+gXwPYunexIc0AfRuEOlMOTP8GcZOg/+wgfRzCq8KO0iH6OQS3mPbCEH0dxpWmkfR3GPJ6F4fp8wjkdpUj9HsEZspd9N2F5sAyw2kX/Xch13Bx6jYXOXDhL5Een4s8uFCTKYxwkws3HpEDu8mHG782iQ3d5MSN/WK3iJu8uHGfIdbSdA+58eCHCXGwh/x4IFQxpCFHHshjFQ958kAum+olV15IjFZ5yZcXZj14yZkXEoNRL3nz4k1hc4aP3PlglQb5yJ8PSVkXPnLow+vChlM+8ujDjULmGX5y6UdQyJfnJ59+lIhxa/3k1I9rpPF+8hrAiNhuVoDcBvBCkXgC5DcAUU4GseQ4AEFjxViAPAexTi4MkusgJkugguQ7CDHFtPYgOQ9Ctt25IHkP4V9hW06I3IfQKGS2hch/CCvMg5mDEP4QY4yHmIcwDotjF4SZizCWyAuGmY8wfpFxCDMnYewTuE+EmZcI7pWDRJibCL4TuFZFmJ8ITPwizFEEEpfUKPMUhbR3cZS5ikLasT3KfEVhyhdlzqL4Sow7Jca8xbBF7hhj7mK4RQoYY/5iiMfkwxzG8Fq1ADXOPMZxgxQ6zlzG4ZdfV3HmM45XBKZanDmN42ppSIJ5TWBIYLA6wdwmUCi/vhLMbwLppnHMcQJSlswk85yEHGNtkrlOwvw6SzLfSchlp5PMuULfFeZdof8Kc6+QA4X5V8iDwh5QyIXCPlDIh8JeUMiJwn5QyIvCnlDJjcq+UMmPyt5QyZHK/lDJk8oeUcmVyj5RyZfKXlHJmcp+Ucmbyp7RyJ3GvtHIn8be0cihxv7RIGWv0thDGsyfBxr7SCOfGntJI6ca+0kjrzp7Sie3OvtKJ786e0snxzr7SyfPOntMJ9c6+0wn3zp7TSfnOv4DUEsDBC0AAAAIAAAAIQANbJ7D//////////8JABQAdHJhbnMubnB5AQAQALAAAAAAAAAAXwAAAAAAAACb7BfqGxDJyFDGUK2eklqcXKRupaBuk2ahrqOgnpZfVFKUmBefX5SSChJ3S8wpTgWKF2ckFqQC+RpGOgrGmjoKtQpkA65ZM0Fgpz2EPmlvDAaXofyb9gxg8AAq/tgeAFBLAwQtAAAACAAAACEA6wFu0///////////EwAUAG1vY2FwX2ZyYW1lcmF0ZS5ucHkBABAAiAAAAAAAAABHAAAAAAAAAJvsF+obEMnIUMZQrZ6SWpxcpG6loG6TZqGuo6Cell9UUpSYF59flJIKEndLzClOBYoXZyQWpAL5Gpo6CrUKFAEuBjCIcwAAUEsDBC0AAAAIAAAAIQDyN4Q4//////////8KABQAZ2VuZGVyLm5weQEAEACGAAAAAAAAAEgAAAAAAAAAm+wX6hsQychQxlCtnpJanFykbqWgXhNspq6joJ6WX1RSlJgXn1+UkgoSd0vMKU4FihdnJBakAvkamjoKtQoUAa601NzEnFQAUEsBAi0DLQAAAAgAAAAhAN/owGAsBQAAQAoAAAkAAAAAAAAAAAAAAIABAAAAAHBvc2VzLm5weVBLAQItAy0AAAAIAAAAIQANbJ7DXwAAALAAAAAJAAAAAAAAAAAAAACAAWcFAAB0cmFucy5ucHlQSwECLQMtAAAACAAAACEA6wFu00cAAACIAAAAEwAAAAAAAAAAAAAAgAEBBgAAbW9jYXBfZnJhbWVyYXRlLm5weVBLAQItAy0AAAAIAAAAIQDyN4Q4SAAAAIYAAAAKAAAAAAAAAAAAAACAAY0GAABnZW5kZXIubnB5UEsFBgAAAAAEAAQA5wAAABEHAAAAAA==';
const b64 = (s: string) => Uint8Array.from(Buffer.from(s, 'base64'));

/** Hand-built .npy with a chosen format version and header text. */
function npyBytes(version: 1 | 2 | 3, header: string, data: Uint8Array): Uint8Array {
  const pre = version === 1 ? 10 : 12;
  let h = header;
  h += ' '.repeat((64 - ((pre + h.length + 1) % 64)) % 64) + '\n';
  const hb = new TextEncoder().encode(h);
  const out = new Uint8Array(pre + hb.length + data.length);
  out.set([0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59, version, 0]);
  const dv = new DataView(out.buffer);
  if (version === 1) dv.setUint16(8, hb.length, true); else dv.setUint32(8, hb.length, true);
  out.set(hb, pre);
  out.set(data, pre + hb.length);
  return out;
}

describe('npy', () => {
  it('reads numpy-written stored npz (zip64) with every dtype in it', () => {
    const a = parseNpz(b64(NUMPY_SAVEZ));
    expect([...a.keys()].sort()).toEqual(['flags', 'gender', 'ids', 'mocap_frame_rate', 'poses', 'trans', 'u']);
    const poses = a.get('poses')!;
    expect(poses.dtype).toBe('<f4');
    expect(poses.shape).toEqual([2, 66]);
    expect(poses.data[131]).toBeCloseTo(1.31, 6);
    expect([...a.get('trans')!.data]).toEqual([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    expect(a.get('mocap_frame_rate')!.shape).toEqual([]);
    expect([...a.get('mocap_frame_rate')!.data]).toEqual([60]);
    expect(a.get('gender')!.strings).toEqual(['male']);
    expect([...(a.get('ids')!.data as BigInt64Array)]).toEqual([1n, -2n, 3n]);
    expect(a.get('flags')!.dtype).toBe('|b1');
    expect([...a.get('flags')!.data]).toEqual([1, 0]);
    expect([...a.get('u')!.data]).toEqual([7, 8]);
    expect(a.get('u')!.data).toBeInstanceOf(Uint16Array);
  });

  it('parses from a Node Buffer (slice() is a view there)', () => {
    const bytes = Buffer.from(writeNpy({ dtype: '<f4', shape: [2], data: new Float32Array([3, 4]) }));
    expect([...parseNpy(bytes).data]).toEqual([3, 4]);
  });

  it('reads numpy-written deflated npz and filters keys', () => {
    const all = parseNpz(b64(NUMPY_SAVEZ_COMPRESSED));
    expect(all.get('poses')!.data[311]).toBeCloseTo(0.311, 12);
    expect(all.get('gender')!.strings).toEqual(['female']);
    const some = parseNpz(b64(NUMPY_SAVEZ_COMPRESSED), ['trans']);
    expect([...some.keys()]).toEqual(['trans']);
  });

  it('reads format versions 1, 2 and 3 headers', () => {
    const data = new Uint8Array(new Int32Array([5, -6, 7, 8, 9, 10]).buffer);
    for (const v of [1, 2, 3] as const) {
      const a = parseNpy(npyBytes(v, "{'descr': '<i4', 'fortran_order': False, 'shape': (2, 3), }", data));
      expect(a.shape).toEqual([2, 3]);
      expect([...a.data]).toEqual([5, -6, 7, 8, 9, 10]);
    }
  });

  it('rejects Fortran order, object arrays, unknown dtypes and truncated data with clear messages', () => {
    const d = new Uint8Array(24);
    expect(() => parseNpy(npyBytes(1, "{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", d), 'x'))
      .toThrow(/npy\.parseNpy\(x\): Fortran-order arrays are not supported/);
    expect(() => parseNpy(npyBytes(1, "{'descr': '|O', 'fortran_order': False, 'shape': (3,), }", d), 'obj'))
      .toThrow(/npy\.parseNpy\(obj\): object arrays \(dtype \|O\)/);
    expect(() => parseNpy(npyBytes(1, "{'descr': '>f4', 'fortran_order': False, 'shape': (3,), }", d)))
      .toThrow(/unsupported dtype >f4/);
    expect(() => parseNpy(npyBytes(1, "{'descr': '<f8', 'fortran_order': False, 'shape': (4,), }", d)))
      .toThrow(/data truncated \(24 of 32 bytes/);
    expect(() => parseNpy(new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]))).toThrow(/bad magic/);
    expect(() => parseNpz(new Uint8Array([1, 2, 3]))).toThrow(/npy\.parseNpz: not a readable zip/);
  });

  it('writes and reads back every supported dtype, stored and deflated', () => {
    const arrays: Record<string, NpyArray> = {
      f4: { dtype: '<f4', shape: [2, 2], data: new Float32Array([1.5, -2, 3, 4]) },
      f8: { dtype: '<f8', shape: [3], data: new Float64Array([Math.PI, -1e-300, 7]) },
      i4: { dtype: '<i4', shape: [1, 1, 2], data: new Int32Array([-5, 2 ** 31 - 1]) },
      i8: { dtype: '<i8', shape: [2], data: new BigInt64Array([-(2n ** 40n), 3n]) },
      u4: { dtype: '<u4', shape: [1], data: new Uint32Array([2 ** 32 - 1]) },
      u1: { dtype: '|u1', shape: [2], data: new Uint8Array([0, 255]) },
      u2: { dtype: '<u2', shape: [2], data: new Uint16Array([65535, 1]) },
      b1: { dtype: '|b1', shape: [3], data: new Uint8Array([1, 0, 1]) },
      s: { dtype: '<f8', shape: [], data: new Float64Array([20]) },
    };
    for (const compress of [false, true]) {
      const bytes = writeNpz(arrays, compress);
      // zip local header: compression method at byte 8 (0 stored, 8 deflate)
      expect(bytes[8]).toBe(compress ? 8 : 0);
      const back = parseNpz(bytes);
      for (const [k, a] of Object.entries(arrays)) {
        const b = back.get(k)!;
        expect(b.dtype).toBe(a.dtype);
        expect(b.shape).toEqual(a.shape);
        expect(b.data.constructor).toBe(a.data.constructor);
        expect(Array.from(b.data as ArrayLike<number | bigint>)).toEqual(Array.from(a.data as ArrayLike<number | bigint>));
      }
    }
    const one = writeNpy(arrays.f4);
    expect((10 + new DataView(one.buffer).getUint16(8, true)) % 64).toBe(0);
  });

  it('refuses to write data that disagrees with its dtype or shape', () => {
    expect(() => writeNpy({ dtype: '<f4', shape: [3], data: new Float32Array(2) })).toThrow(/npy\.writeNpy: shape \(3\) holds 3 values, data has 2/);
    expect(() => writeNpy({ dtype: '<f8', shape: [2], data: new Float32Array(2) })).toThrow(/Float32Array, not dtype <f8/);
  });
});
