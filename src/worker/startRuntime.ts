/**
 * Starting onnxruntime's WASM runtime before the models arrive.
 *
 * onnxruntime-web fetches, compiles and instantiates its ~14 MB WebAssembly module on the first
 * `InferenceSession.create`; with the bundle's models that first create happens only after the page
 * has read the manifest and the worker has downloaded and hashed the models. Creating a session on a
 * one-node graph as the worker starts moves that work alongside the downloads.
 */
import type * as Ort from 'onnxruntime-web';

type OrtWithEnv = Pick<typeof Ort, 'InferenceSession' | 'env'>;

// ---- a protobuf writer just large enough for one ONNX ModelProto ------------------------------------

function varint(n: number): number[] {
  const out: number[] = [];
  while (n > 0x7f) { out.push((n & 0x7f) | 0x80); n >>>= 7; }
  out.push(n);
  return out;
}
/** A length-delimited field (wire type 2): a string, bytes or a nested message. */
function field(num: number, body: number[] | string): number[] {
  const bytes = typeof body === 'string' ? Array.from(new TextEncoder().encode(body)) : body;
  return [...varint((num << 3) | 2), ...varint(bytes.length), ...bytes];
}
/** A varint field (wire type 0). */
function int(num: number, v: number): number[] {
  return [...varint(num << 3), ...varint(v)];
}

/** ValueInfoProto: a float32 tensor of shape [1]. */
function floatVector(name: string): number[] {
  const dim = field(1, int(1, 1)); // TensorShapeProto.dim { dim_value: 1 }
  const tensorType = [...int(1, 1), ...field(2, dim)]; // TypeProto.Tensor { elem_type: FLOAT, shape }
  return [...field(1, name), ...field(2, field(1, tensorType))]; // { name, type { tensor_type } }
}

/**
 * The smallest useful ONNX model, `y = Identity(x)` on float32[1] (IR version 7, opset 13): 65 bytes,
 * built here rather than fetched so that starting the runtime waits on nothing.
 */
export const IDENTITY_MODEL: Uint8Array = (() => {
  const node = [...field(1, 'x'), ...field(2, 'y'), ...field(4, 'Identity')]; // NodeProto
  const graph = [...field(1, node), ...field(2, 'w'), ...field(11, floatVector('x')), ...field(12, floatVector('y'))];
  const opset = [...field(1, ''), ...int(2, 13)]; // OperatorSetIdProto { domain: "", version: 13 }
  return Uint8Array.from([...int(1, 7), ...field(7, graph), ...field(8, opset)]); // ModelProto
})();

/** Points an onnxruntime build at its WebAssembly file and sets its threads (no proxy worker). */
export function configureWasm(ort: Pick<typeof Ort, 'env'>, opts: { wasmUrl: string; threads: number }): void {
  ort.env.wasm.wasmPaths = { wasm: opts.wasmUrl };
  ort.env.wasm.numThreads = opts.threads;
  ort.env.wasm.proxy = false;
}

/**
 * Configures `ort.env.wasm` (configureWasm) and starts the runtime by creating (and releasing) a session on
 * IDENTITY_MODEL. Resolves to the same module, ready for the real sessions; rejects naming the cause.
 */
export async function startWasmRuntime<T extends OrtWithEnv>(ort: T, opts: { wasmUrl: string; threads: number }): Promise<T> {
  configureWasm(ort, opts);
  try {
    const s = await ort.InferenceSession.create(IDENTITY_MODEL, { executionProviders: ['wasm'] });
    await s.release();
  } catch (e) {
    throw new Error(`startRuntime: onnxruntime's WebAssembly runtime did not start (${(e as Error).message ?? String(e)})`);
  }
  return ort;
}
