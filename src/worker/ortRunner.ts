/**
 * A `StepRunner` on onnxruntime sessions (web or node: the ort module is passed in, so the same
 * code runs in the worker and in Node tests). Builds the input tensors of docs/contracts.md,
 * checks the output shape, returns [B, W, 315] float32.
 */
import type * as Ort from 'onnxruntime-web';
import type { ActorBatch, MacvaeBatch, StepRunner } from '../core/multiact';

export type OrtModule = Pick<typeof Ort, 'Tensor' | 'InferenceSession'>;
type Session = Ort.InferenceSession;

const W = 120;
const F = 315;

function i64(ort: OrtModule, v: number[]): Ort.Tensor {
  return new ort.Tensor('int64', BigInt64Array.from(v, (x) => BigInt(x)), [v.length]);
}

/** A SHA-256 of bytes as lowercase hex (WebCrypto; null where it is unavailable, e.g. plain http). */
export async function sha256Hex(bytes: Uint8Array): Promise<string | null> {
  const subtle = (globalThis.crypto as Crypto | undefined)?.subtle;
  if (!subtle) return null;
  const d = new Uint8Array(await subtle.digest('SHA-256', bytes as Uint8Array<ArrayBuffer>));
  return Array.from(d, (x) => x.toString(16).padStart(2, '0')).join('');
}

/** Checks model bytes against the manifest's size and hash; throws naming the file. */
export async function verifyModelBytes(bytes: Uint8Array, file: string, expectBytes: number, expectSha: string): Promise<void> {
  if (bytes.length !== expectBytes) {
    throw new Error(`ortRunner: model file ${file} has ${bytes.length} bytes, the manifest says ${expectBytes} (truncated or replaced?)`);
  }
  const got = await sha256Hex(bytes);
  if (got !== null && got !== expectSha) {
    throw new Error(`ortRunner: model file ${file} is corrupt: sha256 ${got.slice(0, 12)}... differs from the manifest's ${expectSha.slice(0, 12)}...`);
  }
}

function outputOf(results: Ort.InferenceSession.OnnxValueMapType, name: string, batch: number, where: string): Float32Array {
  const t = results[name] as Ort.Tensor | undefined;
  if (!t) throw new Error(`${where}: the model has no output "${name}"`);
  const dims = t.dims;
  if (t.type !== 'float32' || dims.length !== 3 || dims[0] !== batch || dims[1] !== W || dims[2] !== F) {
    throw new Error(`${where}: output "${name}" is ${t.type}[${dims.join(',')}], expected float32[${batch},${W},${F}]`);
  }
  const data = t.data as Float32Array;
  // Copy into a buffer of our own (the tensor may view WASM memory) so it can be transferred.
  const out = new Float32Array(data.length);
  out.set(data);
  t.dispose?.();
  return out;
}

type Kind = 'macvae' | 'actor';
/** A model to make a session of; `options` (if any) override the runner's for this model alone. */
type ModelSpec = { kind: Kind; bytes: Uint8Array; output: string; options?: Ort.InferenceSession.SessionOptions };

async function createSession(ort: OrtModule, m: ModelSpec, options: Ort.InferenceSession.SessionOptions): Promise<Session> {
  try {
    return await ort.InferenceSession.create(m.bytes, { ...options, ...m.options });
  } catch (e) {
    throw new Error(`ortRunner: could not load the ${m.kind} model: ${(e as Error).message ?? String(e)}`);
  }
}

export class OrtStepRunner implements StepRunner {
  /** A session whose creation was deferred (create's `defer`); made by its first step. */
  private pending: { spec: ModelSpec; options: Ort.InferenceSession.SessionOptions; session?: Promise<Session> } | null = null;

  constructor(
    private ort: OrtModule,
    private sessions: { macvae?: Session; actor?: Session },
    private outputNames: { macvae: string; actor?: string },
  ) {}

  /**
   * Creates sessions from model bytes (needs a macvae model). `defer: 'macvae'` (where an actor model
   * is given) creates only the actor session now, so that a first step, which is always ACTOR's, need
   * not wait for MACVAE's; the macvae session is then created by the first macvae step, and an
   * error creating it is that step's error (and every later one's).
   */
  static async create(
    ort: OrtModule,
    models: ModelSpec[],
    options: Ort.InferenceSession.SessionOptions,
    opts: { defer?: 'macvae' } = {},
  ): Promise<OrtStepRunner> {
    const macvae = models.find((m) => m.kind === 'macvae');
    if (!macvae) throw new Error('ortRunner: no macvae model given');
    const defer = opts.defer === 'macvae' && models.some((m) => m.kind === 'actor') ? macvae : null;
    const sessions: { macvae?: Session; actor?: Session } = {};
    const outputs: { macvae?: string; actor?: string } = {};
    for (const m of models) {
      if (m !== defer) sessions[m.kind] = await createSession(ort, m, options);
      outputs[m.kind] = m.output;
    }
    const runner = new OrtStepRunner(ort, sessions, { macvae: macvae.output, actor: outputs.actor });
    if (defer) runner.pending = { spec: defer, options };
    return runner;
  }

  private macvaeSession(): Promise<Session> {
    if (this.sessions.macvae) return Promise.resolve(this.sessions.macvae);
    const p = this.pending;
    if (!p) throw new Error('ortRunner: no macvae session'); // create() guarantees one or the other
    p.session ??= createSession(this.ort, p.spec, p.options).then((s) => { this.sessions.macvae = s; return s; });
    return p.session;
  }

  get hasActor(): boolean {
    return this.sessions.actor !== undefined;
  }

  async macvae(b: MacvaeBatch): Promise<Float32Array> {
    const ort = this.ort;
    const D = b.zP.length / b.batch;
    const feeds: Record<string, Ort.Tensor> = {
      prev: new ort.Tensor('float32', b.prev, [b.batch, W, F]),
      prev_len: i64(ort, b.prevLen),
      trans_len: i64(ort, b.transLen),
      curr_len: i64(ort, b.currLen),
      action: i64(ort, b.action),
      style: i64(ort, b.style),
      z_p: new ort.Tensor('float32', b.zP, [b.batch, D]),
      z_c: new ort.Tensor('float32', b.zC, [b.batch, D]),
    };
    const res = await (await this.macvaeSession()).run(feeds);
    return outputOf(res, this.outputNames.macvae, b.batch, 'ortRunner.macvae');
  }

  async actor(b: ActorBatch): Promise<Float32Array> {
    const s = this.sessions.actor;
    if (!s || !this.outputNames.actor) throw new Error('ortRunner: this bundle has no actor model');
    const ort = this.ort;
    const D = b.z.length / b.batch;
    const res = await s.run({
      action: i64(ort, b.action),
      style: i64(ort, b.style),
      length: i64(ort, b.length),
      z: new ort.Tensor('float32', b.z, [b.batch, D]),
    });
    return outputOf(res, this.outputNames.actor, b.batch, 'ortRunner.actor');
  }

  async release(): Promise<void> {
    const pending = this.pending?.session;
    if (pending) await pending.catch(() => {}); // created (or failed) before it can be released
    this.pending = null;
    await this.sessions.macvae?.release();
    await this.sessions.actor?.release();
  }
}
