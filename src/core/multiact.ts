/**
 * The MultiAct generation loop (DESIGN §5), independent of onnxruntime: it drives a `StepRunner`.
 *
 * Step 0: ACTOR generates the first action (or, for a bundle without ACTOR, MACVAE continues from
 * the manifest's neutral standing pose). Step k > 0: take the previous action motion S_p (its last
 * min(len, W - l_t - l_c) frames, at least 4), canonicalize it (as the macvae config's `canon` says:
 * face-front, or face-front keeping the height) with anchor = its last frame, run MACVAE with the next label and the step's seeded noise, uncanonicalize [T, S_c] and
 * append it.
 *
 * Results are cached by a hash of the timeline prefix they depend on, so editing chip k
 * regenerates from k onward only. Steps are emitted as soon as each exists.
 */
import { FRAME_DIM } from './frame';
import { labelIndex, modelOf, styleIndex, type Manifest } from './manifest';
import { deriveSeed, normals } from './rng';
import { MIN_PREV, transitionOf, type Segment, type Timeline } from './timeline';
import { canonicalizerFor, uncanonicalize } from './canonicalize';

/** A MACVAE batch (B items). `prev` is [B, W, 315], left-aligned, zero beyond prevLen. */
export interface MacvaeBatch {
  batch: number;
  prev: Float32Array;
  prevLen: number[];
  transLen: number[];
  currLen: number[];
  action: number[];
  style: number[];
  /** [B, D] each. */
  zP: Float32Array;
  zC: Float32Array;
}

/** An ACTOR batch (B items); z is [B, D]. */
export interface ActorBatch {
  batch: number;
  action: number[];
  style: number[];
  length: number[];
  z: Float32Array;
}

/** What the loop needs from a model backend: both return [B, W, 315] float32. */
export interface StepRunner {
  macvae(b: MacvaeBatch): Promise<Float32Array>;
  actor(b: ActorBatch): Promise<Float32Array>;
}

/** One generated step, in world coordinates. */
export interface StepResult {
  key: string;
  /** Transition T (transLen frames; empty for an ACTOR first step) and action S (currLen frames). */
  transition: Float32Array;
  action: Float32Array;
  transLen: number;
  currLen: number;
  seed: number;
  /** Wall time of the model call (ms); 0 for a step read from the store. */
  ms: number;
  /** Read from the step store (an earlier visit's result), not generated now. */
  stored?: boolean;
}

/**
 * Steps kept across visits (src/core/stepStore.ts: IndexedDB), read before the model is asked and
 * written after it answers. A stored step is used only where it fits its spec (`storedStepProblem`).
 */
export interface StepStore {
  get(key: string): Promise<StepResult | undefined>;
  put(result: StepResult): Promise<void>;
}

/** Why a stored result cannot stand for the step `key` with `spec` (null: it can). */
export function storedStepProblem(r: StepResult | undefined, key: string, spec: StepSpec): string | null {
  if (!r) return 'none stored';
  if (r.key !== key) return `key ${r.key}, not ${key}`;
  if (r.transLen !== spec.transLen || r.currLen !== spec.currLen || r.seed !== spec.seed) {
    return `lengths ${r.transLen}/${r.currLen} seed ${r.seed}, not ${spec.transLen}/${spec.currLen} seed ${spec.seed}`;
  }
  if (!(r.transition instanceof Float32Array) || !(r.action instanceof Float32Array)
    || r.transition.length !== r.transLen * FRAME_DIM || r.action.length !== r.currLen * FRAME_DIM) {
    return `frame arrays of ${r.transition?.length}/${r.action?.length} values, not ${r.transLen * FRAME_DIM}/${r.currLen * FRAME_DIM}`;
  }
  for (const a of [r.transition, r.action]) for (let i = 0; i < a.length; i++) if (!Number.isFinite(a[i])) return `a non-finite value at ${i}`;
  return null;
}

export type SegmentState = 'pending' | 'generating' | 'ready' | 'error';

export interface LoopEvents {
  /** The emitted sequence keeps steps [0, keep); later ones will be re-emitted. */
  reset?(keep: number): void;
  /** Step `index` of the current timeline exists. */
  step?(index: number, result: StepResult, segment: Segment): void;
  state?(segmentId: string, state: SegmentState, error?: { name: string; message: string }): void;
  /** Every step of the current timeline exists. */
  idle?(): void;
}

const W = 120;

/** 32-bit FNV-1a of a string, as 8 hex digits. */
function fnv(s: string): string {
  let h = 0x811c9dc5;
  for (let i = 0; i < s.length; i++) h = Math.imul(h ^ s.charCodeAt(i), 0x01000193) >>> 0;
  return h.toString(16).padStart(8, '0');
}

/** The parameters that fix one step's output given the previous one. */
export interface StepSpec {
  label: string;
  style: string;
  transLen: number;
  currLen: number;
  seed: number;
}

export function stepSpec(seg: Segment, m: Manifest, index: number): StepSpec {
  const first = index === 0 && modelOf(m, 'actor') !== undefined;
  return { label: seg.label, style: seg.style, transLen: first ? 0 : transitionOf(seg, m), currLen: seg.duration, seed: seg.seed };
}

/**
 * Cache keys of every step of a timeline: key k hashes the model id and the specs of steps 0..k
 * (the full text is chained, so equal keys mean equal prefixes up to a 2^-64 collision).
 */
export function prefixKeys(t: Timeline, m: Manifest): string[] {
  const keys: string[] = [];
  let chain = `${m.id}`;
  t.segments.forEach((seg, i) => {
    const s = stepSpec(seg, m, i);
    chain = `${chain}|${s.label}/${s.style}/${s.transLen}/${s.currLen}/${s.seed}`;
    keys.push(`${i}:${fnv(chain)}${fnv(`${chain.length}#${chain}`)}`);
  });
  return keys;
}

/** Latent size of a model kind. */
function latent(m: Manifest, kind: 'actor' | 'macvae'): number {
  const e = modelOf(m, kind);
  if (!e) throw new Error(`multiact: the bundle ${m.id} has no ${kind} model`);
  return e.latent;
}

/** Frames of `motion` [start, end) as a copy. */
function frames(motion: Float32Array, start: number, end: number): Float32Array {
  return motion.slice(start * FRAME_DIM, end * FRAME_DIM);
}

function checkOutput(out: Float32Array, batch: number, where: string): void {
  if (out.length !== batch * W * FRAME_DIM) {
    throw new Error(`${where}: model output has ${out.length} values, expected ${batch} x ${W} x ${FRAME_DIM}`);
  }
}

function checkFinite(a: Float32Array, where: string): void {
  for (let i = 0; i < a.length; i++) {
    if (!Number.isFinite(a[i])) throw new Error(`${where}: model output value ${a[i]} at ${i} is not finite`);
  }
}

/**
 * Runs one step for B seeds at once. `prevAction` is the world-space action motion of the previous
 * step (null for step 0). Returns B results (same spec, different seeds).
 */
export async function runStep(
  runner: StepRunner, m: Manifest, spec: StepSpec, prevAction: Float32Array | null, seeds: number[], key: string,
): Promise<StepResult[]> {
  const B = seeds.length;
  const action = labelIndex(m, spec.label);
  const style = styleIndex(m, spec.style);
  const t0 = typeof performance !== 'undefined' ? performance.now() : Date.now();
  const now = () => (typeof performance !== 'undefined' ? performance.now() : Date.now());
  if (prevAction === null && modelOf(m, 'actor')) {
    const D = latent(m, 'actor');
    const z = new Float32Array(B * D);
    seeds.forEach((s, b) => z.set(normals(s, D), b * D));
    const out = await runner.actor({
      batch: B, action: seeds.map(() => action), style: seeds.map(() => style), length: seeds.map(() => spec.currLen), z,
    });
    checkOutput(out, B, 'multiact.actor');
    const ms = now() - t0;
    return seeds.map((seed, b) => {
      const a = frames(out, b * W, b * W + spec.currLen);
      checkFinite(a, 'multiact.actor');
      return { key, transition: new Float32Array(0), action: a, transLen: 0, currLen: spec.currLen, seed, ms };
    });
  }
  // Previous motion: the last frames of S_p (or four frames of the neutral pose for step 0).
  let src: Float32Array;
  if (prevAction === null) {
    src = new Float32Array(MIN_PREV * FRAME_DIM);
    for (let i = 0; i < MIN_PREV; i++) src.set(m.neutralPose, i * FRAME_DIM);
  } else {
    src = prevAction;
  }
  const have = src.length / FRAME_DIM;
  const lp = Math.min(have, W - spec.transLen - spec.currLen);
  if (lp < MIN_PREV) {
    throw new Error(`multiact: previous motion gives ${lp} frames (have ${have}, window ${W} - ${spec.transLen} - ${spec.currLen}); need ${MIN_PREV}`);
  }
  const prevWorld = frames(src, have - lp, have);
  const canon = canonicalizerFor(modelOf(m, 'macvae')?.config.canon)(prevWorld, lp - 1);
  const D = latent(m, 'macvae');
  const prev = new Float32Array(B * W * FRAME_DIM);
  const zP = new Float32Array(B * D);
  const zC = new Float32Array(B * D);
  seeds.forEach((s, b) => {
    prev.set(canon.frames, b * W * FRAME_DIM);
    const z = normals(s, 2 * D);
    zP.set(z.subarray(0, D), b * D);
    zC.set(z.subarray(D), b * D);
  });
  const n = spec.transLen + spec.currLen;
  const out = await runner.macvae({
    batch: B, prev, prevLen: seeds.map(() => lp), transLen: seeds.map(() => spec.transLen),
    currLen: seeds.map(() => spec.currLen), action: seeds.map(() => action), style: seeds.map(() => style), zP, zC,
  });
  checkOutput(out, B, 'multiact.macvae');
  const ms = now() - t0;
  return seeds.map((seed, b) => {
    const gen = frames(out, b * W, b * W + n);
    checkFinite(gen, 'multiact.macvae');
    const world = uncanonicalize(gen, canon.C, canon.origin);
    return {
      key, transition: frames(world, 0, spec.transLen), action: frames(world, spec.transLen, n),
      transLen: spec.transLen, currLen: spec.currLen, seed, ms,
    };
  });
}

function errorData(e: unknown): { name: string; message: string } {
  if (e instanceof Error) return { name: e.name, message: e.message };
  return { name: 'Error', message: String(e) };
}

/**
 * Keeps the generated sequence in step with a timeline: call `setTimeline` after every edit; it
 * regenerates from the first changed step, emitting results in order.
 */
export class MultiActLoop {
  private cache = new Map<string, StepResult>();
  private timeline: Timeline | null = null;
  private keys: string[] = [];
  private emitted: string[] = [];
  private running = false;
  private failedKey: string | null = null;
  private readonly cacheLimit: number;
  private readonly store: StepStore | null;
  /** Steps of this loop that came from the store (not the model). */
  storedSteps = 0;

  constructor(private runner: StepRunner, private manifest: Manifest, private events: LoopEvents = {},
    opts: { cacheLimit?: number; store?: StepStore | null } = {}) {
    this.cacheLimit = opts.cacheLimit ?? 512;
    this.store = opts.store ?? null;
  }

  /** Step `key` from the store where one fits (a failing store is a miss: the model runs). */
  private async stored(key: string, spec: StepSpec): Promise<StepResult | null> {
    if (!this.store) return null;
    let r: StepResult | undefined;
    try { r = await this.store.get(key); } catch { return null; }
    if (storedStepProblem(r, key, spec) !== null) return null;
    this.storedSteps++;
    return { ...r!, ms: 0, stored: true };
  }

  /** The results of the current timeline that exist, in order (a prefix). */
  results(): StepResult[] {
    const out: StepResult[] = [];
    for (const k of this.keys) {
      const r = this.cache.get(k);
      if (!r) break;
      out.push(r);
    }
    return out;
  }

  isIdle(): boolean {
    return !this.running && this.results().length === this.keys.length;
  }

  setTimeline(t: Timeline): void {
    this.timeline = t;
    this.keys = prefixKeys(t, this.manifest);
    let keep = 0;
    while (keep < this.emitted.length && keep < this.keys.length && this.emitted[keep] === this.keys[keep]) keep++;
    if (keep < this.emitted.length) {
      this.emitted.length = keep;
      this.events.reset?.(keep);
    }
    this.failedKey = null;
    t.segments.forEach((s, i) => {
      if (i < keep) return;
      this.events.state?.(s.id, this.cache.has(this.keys[i]) ? 'ready' : 'pending');
    });
    this.flush();
    void this.pump();
  }

  /** Emits cached steps that follow the emitted prefix. */
  private flush(): void {
    const t = this.timeline;
    if (!t) return;
    while (this.emitted.length < this.keys.length) {
      const i = this.emitted.length;
      const r = this.cache.get(this.keys[i]);
      if (!r) break;
      this.emitted.push(this.keys[i]);
      this.events.state?.(t.segments[i].id, 'ready');
      this.events.step?.(i, r, t.segments[i]);
    }
    if (this.emitted.length === this.keys.length && !this.running) this.events.idle?.();
  }

  private remember(r: StepResult): void {
    this.cache.delete(r.key);
    this.cache.set(r.key, r);
    while (this.cache.size > this.cacheLimit) {
      const oldest = this.cache.keys().next().value as string;
      if (this.keys.includes(oldest)) break; // never evict what the current timeline uses
      this.cache.delete(oldest);
    }
  }

  private async pump(): Promise<void> {
    if (this.running) return;
    this.running = true;
    try {
      for (;;) {
        const t = this.timeline;
        if (!t) break;
        const i = this.results().length;
        if (i >= this.keys.length) break;
        const key = this.keys[i];
        if (key === this.failedKey) break;
        const seg = t.segments[i];
        const prev = i === 0 ? null : this.cache.get(this.keys[i - 1])!.action;
        this.events.state?.(seg.id, 'generating');
        try {
          const spec = stepSpec(seg, this.manifest, i);
          let r = await this.stored(key, spec);
          if (!r) {
            [r] = await runStep(this.runner, this.manifest, spec, prev, [seg.seed], key);
            this.store?.put(r).catch((e) => console.warn(`multiact: step ${i} was not stored: ${(e as Error).message}`));
          }
          this.remember(r);
        } catch (e) {
          if (this.keys[i] === key) {
            this.failedKey = key;
            this.events.state?.(seg.id, 'error', errorData(e));
          }
        }
        this.flush();
      }
    } finally {
      this.running = false;
    }
    if (this.emitted.length === this.keys.length) this.events.idle?.();
  }

  /** Retries after an error (e.g. once a model is reloaded). */
  retry(): void {
    this.failedKey = null;
    if (this.timeline) this.setTimeline(this.timeline);
  }

  /**
   * N alternative samples of step `index` in one batch, from seeds derived from the chip's seed.
   * Needs the previous step to exist. The caller picks one by setting the chip's seed to its seed.
   */
  async alternatives(index: number, n: number): Promise<StepResult[]> {
    const t = this.timeline;
    if (!t || index < 0 || index >= t.segments.length) throw new RangeError(`multiact: no step ${index} to sample`);
    if (!Number.isInteger(n) || n < 1 || n > 16) throw new RangeError(`multiact: alternatives count ${n} outside 1..16`);
    const seg = t.segments[index];
    const prev = index === 0 ? null : this.cache.get(this.keys[index - 1])?.action;
    if (prev === undefined) throw new Error(`multiact: step ${index} cannot be sampled before step ${index - 1} exists`);
    const seeds = Array.from({ length: n }, (_, k) => deriveSeed(seg.seed, k + 1));
    return runStep(this.runner, this.manifest, stepSpec(seg, this.manifest, index), prev, seeds, '');
  }
}

/** Concatenates step results into one world motion (frames [T_0, S_0, T_1, S_1, ...]). */
export function assemble(results: readonly StepResult[]): Float32Array {
  let n = 0;
  for (const r of results) n += r.transition.length + r.action.length;
  const out = new Float32Array(n);
  let o = 0;
  for (const r of results) {
    out.set(r.transition, o); o += r.transition.length;
    out.set(r.action, o); o += r.action.length;
  }
  return out;
}
