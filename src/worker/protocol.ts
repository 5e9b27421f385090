/**
 * The generator worker protocol: one tagged union each way, an id per request, errors as data,
 * Float32Array buffers transferred (never copied).
 */
import type { ActorBatch, MacvaeBatch } from '../core/multiact';

export type Backend = 'wasm' | 'webgpu';

/**
 * The worker's name (`new Worker(url, { name })`) when its WASM runtime should start with the first
 * `load` request instead of at once: a later visit of a link whose steps are all stored (earlyWorker.ts).
 */
export const DEFERRED_WORKER_NAME = 'multiact-generator:deferred';
export type BackendPreference = 'auto' | Backend;

/** A model file to load: URL, and the size and sha256 the manifest promises. */
export interface ModelFile {
  kind: 'actor' | 'macvae';
  url: string;
  bytes: number;
  sha256: string;
  /** Latent size D of the noise inputs. */
  latent: number;
  /** Input and output names from the manifest. */
  inputs: string[];
  outputs: string[];
}

export interface ErrorData {
  name: string;
  message: string;
}

export type WorkerRequest =
  | { type: 'load'; id: number; models: ModelFile[]; prefer: BackendPreference }
  | { type: 'macvae'; id: number; batch: MacvaeBatch }
  | { type: 'actor'; id: number; batch: ActorBatch }
  | { type: 'dispose'; id: number };

export interface LoadInfo {
  backend: Backend;
  threads: number;
  /**
   * Time to fetch and check the models and create the sessions the first step needs (ms). With an
   * actor model, MACVAE's session is made by the first MACVAE step (or a warm-up) instead.
   */
  loadMs: number;
  /** One warm-up MACVAE step after load (ms), per backend compared (empty: WASM alone, no warm-up). */
  warmupMs: Partial<Record<Backend, number>>;
  /** Why a faster or preferred backend was not used, if so. */
  notes: string[];
  /** Load milestones [name, epoch ms (timeOrigin + now)], for the page's performance timeline. */
  marks?: [string, number][];
}

export type WorkerResponse =
  | { type: 'loaded'; id: number; info: LoadInfo }
  | { type: 'result'; id: number; motion: Float32Array; ms: number }
  | { type: 'progress'; id: number; message: string }
  | { type: 'disposed'; id: number }
  | { type: 'error'; id: number; error: ErrorData };

export function toErrorData(e: unknown): ErrorData {
  if (e instanceof Error) return { name: e.name || 'Error', message: e.message };
  if (typeof e === 'object' && e !== null && 'message' in e) {
    return { name: String((e as { name?: unknown }).name ?? 'Error'), message: String((e as { message: unknown }).message) };
  }
  return { name: 'Error', message: String(e) };
}

/** The buffers of a request to transfer with postMessage. */
export function transferables(msg: WorkerRequest | WorkerResponse): ArrayBuffer[] {
  const out: ArrayBuffer[] = [];
  const add = (a: Float32Array) => {
    if (a.buffer instanceof ArrayBuffer && !out.includes(a.buffer)) out.push(a.buffer);
  };
  switch (msg.type) {
    case 'macvae': add(msg.batch.prev); add(msg.batch.zP); add(msg.batch.zC); break;
    case 'actor': add(msg.batch.z); break;
    case 'result': add(msg.motion); break;
    default: break;
  }
  return out;
}

function isIntList(v: unknown, n: number): v is number[] {
  return Array.isArray(v) && v.length === n && v.every((x) => Number.isInteger(x) && x >= 0 && x <= 1e6);
}

/** Checks a request received by the worker; returns a problem or null. */
export function requestProblem(m: unknown): string | null {
  if (typeof m !== 'object' || m === null) return 'protocol: request is not an object';
  const r = m as Record<string, unknown>;
  if (!Number.isInteger(r.id)) return `protocol: request id ${String(r.id)} is not an integer`;
  switch (r.type) {
    case 'load':
      return Array.isArray(r.models) && r.models.length > 0 ? null : 'protocol: load needs a list of models';
    case 'dispose':
      return null;
    case 'macvae': {
      const b = r.batch as MacvaeBatch | undefined;
      if (!b || !Number.isInteger(b.batch) || b.batch < 1) return 'protocol: macvae batch size must be a positive integer';
      const B = b.batch;
      if (!(b.prev instanceof Float32Array) || b.prev.length !== B * 120 * 315) return `protocol: macvae prev must be Float32Array[${B}*120*315]`;
      if (!(b.zP instanceof Float32Array) || !(b.zC instanceof Float32Array) || b.zP.length % B || b.zC.length !== b.zP.length) {
        return 'protocol: macvae z_p / z_c must be Float32Array[B*D]';
      }
      for (const k of ['prevLen', 'transLen', 'currLen', 'action', 'style'] as const) {
        if (!isIntList(b[k], B)) return `protocol: macvae ${k} must be ${B} non-negative integers`;
      }
      return null;
    }
    case 'actor': {
      const b = r.batch as ActorBatch | undefined;
      if (!b || !Number.isInteger(b.batch) || b.batch < 1) return 'protocol: actor batch size must be a positive integer';
      const B = b.batch;
      if (!(b.z instanceof Float32Array) || b.z.length % B) return 'protocol: actor z must be Float32Array[B*D]';
      for (const k of ['action', 'style', 'length'] as const) {
        if (!isIntList(b[k], B)) return `protocol: actor ${k} must be ${B} non-negative integers`;
      }
      return null;
    }
    default:
      return `protocol: unknown request type ${JSON.stringify(String(r.type)).slice(0, 40)}`;
  }
}
