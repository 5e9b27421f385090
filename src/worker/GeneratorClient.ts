/**
 * The page side of the generator worker: a `StepRunner` over postMessage. It restarts a worker
 * that dies (crash, error event, or no answer within the step timeout), reloads the models, and
 * retries the step once, telling the page what happened.
 */
import type { ActorBatch, MacvaeBatch, StepRunner } from '../core/multiact';
import {
  transferables, type BackendPreference, type ErrorData, type LoadInfo, type ModelFile, type WorkerRequest, type WorkerResponse,
} from './protocol';

/** The part of `Worker` the client uses (so tests can drive it with a scripted worker). */
export interface WorkerLike {
  postMessage(msg: unknown, transfer: Transferable[]): void;
  terminate(): void;
  onmessage: ((ev: MessageEvent) => void) | null;
  onerror: ((ev: ErrorEvent) => void) | null;
  onmessageerror?: ((ev: MessageEvent) => void) | null;
}

export class WorkerError extends Error {
  constructor(data: ErrorData) {
    super(data.message);
    this.name = data.name || 'WorkerError';
  }
}

class WorkerDied extends Error {
  constructor(reason: string) {
    super(reason);
    this.name = 'WorkerDied';
  }
}

export interface ClientEvents {
  progress?(message: string): void;
  /** The worker died and was restarted (reason), before the step is retried. */
  restarted?(reason: string): void;
  loaded?(info: LoadInfo): void;
}

interface Pending {
  resolve(r: WorkerResponse): void;
  reject(e: Error): void;
  timer: ReturnType<typeof setTimeout> | null;
}

function cloneBatch<T extends MacvaeBatch | ActorBatch>(b: T): T {
  const c = { ...b } as Record<string, unknown>;
  for (const [k, v] of Object.entries(b)) {
    if (v instanceof Float32Array) c[k] = v.slice();
    else if (Array.isArray(v)) c[k] = v.slice();
  }
  return c as T;
}

export class GeneratorClient implements StepRunner {
  private worker: WorkerLike | null = null;
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private loading: Promise<LoadInfo> | null = null;
  info: LoadInfo | null = null;
  restarts = 0;

  constructor(
    private factory: () => WorkerLike,
    private models: ModelFile[],
    private prefer: BackendPreference = 'auto',
    private events: ClientEvents = {},
    private opts: { stepTimeoutMs?: number; loadTimeoutMs?: number; maxRestarts?: number } = {},
  ) {}

  private spawn(): WorkerLike {
    const w = this.factory();
    w.onmessage = (ev: MessageEvent) => this.receive(w, ev.data as WorkerResponse);
    w.onerror = (ev: ErrorEvent) => {
      ev.preventDefault?.();
      const msg = ev.message;
      this.die(w, `the generator worker crashed${msg ? `: ${msg}` : ''}`);
    };
    w.onmessageerror = () => this.die(w, 'the generator worker sent a message that could not be read');
    this.worker = w;
    return w;
  }

  private receive(w: WorkerLike, msg: WorkerResponse): void {
    if (w !== this.worker || typeof msg !== 'object' || msg === null) return;
    if (msg.type === 'progress') {
      this.events.progress?.(msg.message);
      return;
    }
    const p = this.pending.get(msg.id);
    if (!p) return;
    this.pending.delete(msg.id);
    if (p.timer) clearTimeout(p.timer);
    p.resolve(msg);
  }

  private die(w: WorkerLike, reason: string): void {
    if (w !== this.worker) return;
    this.worker = null;
    this.info = null;
    this.loading = null;
    try { w.terminate(); } catch { /* already gone */ }
    const all = [...this.pending.values()];
    this.pending.clear();
    for (const p of all) {
      if (p.timer) clearTimeout(p.timer);
      p.reject(new WorkerDied(reason));
    }
  }

  private request(w: WorkerLike, req: WorkerRequest, timeoutMs: number): Promise<WorkerResponse> {
    return new Promise((resolve, reject) => {
      const timer = timeoutMs > 0
        ? setTimeout(() => this.die(w, `the generator worker did not answer within ${Math.round(timeoutMs / 1000)} s`), timeoutMs)
        : null;
      this.pending.set(req.id, { resolve, reject, timer });
      try {
        w.postMessage(req, transferables(req));
      } catch (e) {
        this.pending.delete(req.id);
        if (timer) clearTimeout(timer);
        reject(e as Error);
      }
    });
  }

  /** Starts the step timeout of a request sent without one (see step()). */
  private armTimeout(w: WorkerLike, id: number, timeoutMs: number): void {
    const p = this.pending.get(id);
    if (!p || p.timer || timeoutMs <= 0) return;
    p.timer = setTimeout(() => this.die(w, `the generator worker did not answer within ${Math.round(timeoutMs / 1000)} s`), timeoutMs);
  }

  /** Starts the worker and loads the models (once; concurrent callers share it). */
  load(): Promise<LoadInfo> {
    if (this.info && this.worker) return Promise.resolve(this.info);
    if (this.loading) return this.loading;
    const w = this.worker ?? this.spawn();
    this.loading = (async () => {
      const res = await this.request(w, { type: 'load', id: this.nextId++, models: this.models, prefer: this.prefer }, this.opts.loadTimeoutMs ?? 180000);
      if (res.type === 'error') {
        this.loading = null;
        throw new WorkerError(res.error);
      }
      if (res.type !== 'loaded') throw new Error(`GeneratorClient: load answered ${res.type}`);
      this.info = res.info;
      this.events.loaded?.(res.info);
      return res.info;
    })();
    this.loading.catch(() => { this.loading = null; });
    return this.loading;
  }

  private async step(type: 'macvae' | 'actor', batch: MacvaeBatch | ActorBatch): Promise<Float32Array> {
    const max = this.opts.maxRestarts ?? 1;
    for (let attempt = 0; ; attempt++) {
      const copy = attempt < max ? cloneBatch(batch) : batch; // the request transfers its buffers
      try {
        const timeoutMs = this.opts.stepTimeoutMs ?? 60000;
        const loaded = this.info && this.worker ? null : this.load();
        const w = this.worker!;
        const id = this.nextId++;
        const req = (type === 'macvae'
          ? { type, id, batch: copy as MacvaeBatch }
          : { type, id, batch: copy as ActorBatch }) as WorkerRequest;
        let res: WorkerResponse;
        if (loaded) {
          // Loading: the step is sent now, behind the load (the worker runs requests in order), so
          // that it starts the moment the models are ready, not a round trip through this (busy,
          // at page load) thread later. Its timeout starts once the load is done; a failed load
          // is this step's error (the worker's answer to the step is then dropped).
          const answer = this.request(w, req, 0);
          answer.catch(() => {});
          await loaded;
          this.armTimeout(w, id, timeoutMs);
          res = await answer;
        } else res = await this.request(w, req, timeoutMs);
        if (res.type === 'error') throw new WorkerError(res.error);
        if (res.type !== 'result') throw new Error(`GeneratorClient: ${type} answered ${res.type}`);
        return res.motion;
      } catch (e) {
        if (!(e instanceof WorkerDied) || attempt >= max) throw e;
        this.restarts++;
        this.events.restarted?.(`${e.message}; restarted it and retrying the step`);
      }
    }
  }

  macvae(b: MacvaeBatch): Promise<Float32Array> {
    return this.step('macvae', b);
  }

  actor(b: ActorBatch): Promise<Float32Array> {
    return this.step('actor', b);
  }

  /** Stops the worker. */
  dispose(): void {
    const w = this.worker;
    if (w) this.die(w, 'the generator was disposed');
  }
}
