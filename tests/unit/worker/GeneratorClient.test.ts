import { describe, expect, it } from 'vitest';
import { GeneratorClient, WorkerError, type WorkerLike } from '../../../src/worker/GeneratorClient';
import { requestProblem, type ModelFile, type WorkerRequest, type WorkerResponse } from '../../../src/worker/protocol';
import type { MacvaeBatch } from '../../../src/core/multiact';

const models: ModelFile[] = [{ kind: 'macvae', url: 'm.onnx', bytes: 1, sha256: 'x', latent: 2, inputs: [], outputs: ['motion'] }];

type Behaviour = (req: WorkerRequest, w: ScriptedWorker) => void;

/** A worker driven by a script: answers asynchronously, like a real one, and can die. */
class ScriptedWorker implements WorkerLike {
  onmessage: ((ev: MessageEvent) => void) | null = null;
  onerror: ((ev: ErrorEvent) => void) | null = null;
  terminated = false;
  received: WorkerRequest[] = [];
  constructor(private behave: Behaviour) {}
  postMessage(msg: unknown, transfer: Transferable[]): void {
    const req = msg as WorkerRequest;
    if (req.type === 'macvae') expect(transfer).toContain(req.batch.prev.buffer);
    expect(requestProblem(req)).toBeNull();
    this.received.push(req);
    setTimeout(() => { if (!this.terminated) this.behave(req, this); }, 1);
  }
  reply(r: WorkerResponse): void { this.onmessage?.({ data: r } as MessageEvent); }
  crash(message: string): void { this.onerror?.({ message, preventDefault() {} } as unknown as ErrorEvent); }
  terminate(): void { this.terminated = true; }
}

function batch(): MacvaeBatch {
  return {
    batch: 1, prev: new Float32Array(120 * 315).fill(0.5), prevLen: [4], transLen: [10], currLen: [20],
    action: [1], style: [0], zP: new Float32Array(2), zC: new Float32Array(2),
  };
}

const normal: Behaviour = (req, w) => {
  if (req.type === 'load') w.reply({ type: 'loaded', id: req.id, info: { backend: 'wasm', threads: 1, loadMs: 1, warmupMs: { wasm: 1 }, notes: [] } });
  if (req.type === 'macvae') w.reply({ type: 'result', id: req.id, motion: new Float32Array(120 * 315).fill(req.batch.prev[0]), ms: 1 });
};

describe('GeneratorClient', () => {
  it('sends the first step behind the load, before the load is answered', async () => {
    let answerLoad: () => void = () => {};
    const w = new ScriptedWorker((req, self) => {
      if (req.type === 'load') answerLoad = () => normal(req, self);
      else normal(req, self);
    });
    const c = new GeneratorClient(() => w, models);
    const step = c.macvae(batch());
    await new Promise((r) => setTimeout(r, 20));
    // the worker already holds the step (it runs its requests in order, after the load)
    expect(w.received.map((r) => r.type)).toEqual(['load', 'macvae']);
    answerLoad();
    expect((await step)[0]).toBe(0.5);
  });

  it('starts a step\'s timeout only once the load behind which it was sent is done', async () => {
    const w = new ScriptedWorker((req, self) => {
      if (req.type === 'load') setTimeout(() => normal(req, self), 80); // a load longer than the step timeout
      else normal(req, self);
    });
    const c = new GeneratorClient(() => w, models, 'auto', {}, { stepTimeoutMs: 30 });
    expect((await c.macvae(batch())).length).toBe(120 * 315);
    expect(w.terminated).toBe(false);
  });

  it('fails a step sent behind a failed load with the load\'s error', async () => {
    const w = new ScriptedWorker((req, self) => {
      if (req.type === 'load') self.reply({ type: 'error', id: req.id, error: { name: 'Error', message: 'ortRunner: could not load the macvae model: bad bytes' } });
      else self.reply({ type: 'error', id: req.id, error: { name: 'Error', message: 'generator.worker: macvae step before the models were loaded' } });
    });
    const c = new GeneratorClient(() => w, models);
    await expect(c.macvae(batch())).rejects.toThrow(/could not load the macvae model: bad bytes/);
  });

  it('loads once and runs steps', async () => {
    const workers: ScriptedWorker[] = [];
    const c = new GeneratorClient(() => { const w = new ScriptedWorker(normal); workers.push(w); return w; }, models);
    const [a, b] = await Promise.all([c.macvae(batch()), c.macvae(batch())]);
    expect(a[0]).toBe(0.5);
    expect(b.length).toBe(120 * 315);
    expect(workers.length).toBe(1);
    expect(workers[0].received.filter((r) => r.type === 'load').length).toBe(1);
    expect(c.info?.backend).toBe('wasm');
  });

  it('restarts a worker that crashes mid-step and retries the step', async () => {
    const workers: ScriptedWorker[] = [];
    const reasons: string[] = [];
    const c = new GeneratorClient(() => {
      const first = workers.length === 0;
      const w = new ScriptedWorker((req, self) => {
        if (first && req.type === 'macvae') self.crash('RuntimeError: memory access out of bounds');
        else normal(req, self);
      });
      workers.push(w);
      return w;
    }, models, 'auto', { restarted: (r) => reasons.push(r) });
    const out = await c.macvae(batch());
    expect(out[0]).toBe(0.5); // the retried step got the original inputs, not a detached buffer
    expect(workers.length).toBe(2);
    expect(workers[0].terminated).toBe(true);
    expect(c.restarts).toBe(1);
    expect(reasons[0]).toMatch(/crashed: RuntimeError: memory access out of bounds; restarted it and retrying/);
  });

  it('treats a silent worker as dead after the step timeout', async () => {
    let n = 0;
    const c = new GeneratorClient(() => {
      const k = n++;
      return new ScriptedWorker((req, self) => { if (k > 0 || req.type === 'load') normal(req, self); });
    }, models, 'auto', {}, { stepTimeoutMs: 30 });
    const out = await c.macvae(batch());
    expect(out.length).toBe(120 * 315);
    expect(n).toBe(2);
  });

  it('gives up after maxRestarts with the reason', async () => {
    const c = new GeneratorClient(() => new ScriptedWorker((req, self) => {
      if (req.type === 'load') normal(req, self); else self.crash('boom');
    }), models);
    await expect(c.macvae(batch())).rejects.toThrow(/crashed: boom/);
  });

  it('passes errors from the worker as data', async () => {
    const c = new GeneratorClient(() => new ScriptedWorker((req, self) => {
      if (req.type === 'load') self.reply({ type: 'error', id: req.id, error: { name: 'ModelError', message: 'ortRunner: model file m.onnx is corrupt' } });
    }), models);
    const err = await c.load().catch((e) => e);
    expect(err).toBeInstanceOf(WorkerError);
    expect(err.name).toBe('ModelError');
    expect(err.message).toMatch(/corrupt/);
  });

  it('validates requests', () => {
    expect(requestProblem(null)).toMatch(/not an object/);
    expect(requestProblem({ id: 1, type: 'nope' })).toMatch(/unknown request type/);
    expect(requestProblem({ id: 1, type: 'macvae', batch: { ...batch(), prev: new Float32Array(3) } })).toMatch(/prev must be/);
    expect(requestProblem({ id: 1, type: 'macvae', batch: { ...batch(), currLen: [-1] } })).toMatch(/currLen/);
    expect(requestProblem({ id: 1, type: 'macvae', batch: batch() })).toBeNull();
  });
});
