/** The one-node graph that starts onnxruntime's WASM runtime, run through onnxruntime-web in Node. */
import { describe, expect, it } from 'vitest';
import * as ort from 'onnxruntime-web';
import { IDENTITY_MODEL, startWasmRuntime } from '../../../src/worker/startRuntime';

describe('startRuntime', () => {
  it('IDENTITY_MODEL is a valid ONNX model computing y = x on float32[1]', async () => {
    ort.env.wasm.numThreads = 1;
    const s = await ort.InferenceSession.create(IDENTITY_MODEL, { executionProviders: ['wasm'] });
    expect(s.inputNames).toEqual(['x']);
    expect(s.outputNames).toEqual(['y']);
    const out = await s.run({ x: new ort.Tensor('float32', Float32Array.of(2.5), [1]) });
    expect(Array.from(out.y.data as Float32Array)).toEqual([2.5]);
    await s.release();
  });

  it('configures the runtime, and names the cause when it cannot start', async () => {
    const env = { wasm: {} as Record<string, unknown> };
    const created: Uint8Array[] = [];
    const fake = {
      env,
      InferenceSession: { create: async (b: Uint8Array) => { created.push(b); return { release: async () => {} }; } },
    } as unknown as Parameters<typeof startWasmRuntime>[0];
    await expect(startWasmRuntime(fake, { wasmUrl: '/a/ort.wasm', threads: 3 })).resolves.toBe(fake);
    expect(env.wasm).toEqual({ wasmPaths: { wasm: '/a/ort.wasm' }, numThreads: 3, proxy: false });
    expect(created).toEqual([IDENTITY_MODEL]);
    const failing = { env: { wasm: {} }, InferenceSession: { create: async () => { throw new Error('no SIMD'); } } } as unknown as Parameters<typeof startWasmRuntime>[0];
    await expect(startWasmRuntime(failing, { wasmUrl: 'x', threads: 1 })).rejects.toThrow(/startRuntime: .*did not start \(no SIMD\)/);
  });
});
