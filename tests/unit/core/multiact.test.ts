import { describe, expect, it } from 'vitest';
import {
  MultiActLoop, assemble, prefixKeys, runStep, stepSpec, storedStepProblem, type ActorBatch, type MacvaeBatch, type StepResult,
  type StepRunner, type StepStore,
} from '../../../src/core/multiact';
import { validateManifest, type Manifest } from '../../../src/core/manifest';
import { applyEdit, emptyTimeline, newSegment, type Timeline } from '../../../src/core/timeline';
import { normals } from '../../../src/core/rng';
import { rawManifest } from './testManifest';

const W = 120;
const F = 315;

/** Writes 6D of Rz(yaw) Rx(90 deg) (an upright body turned by yaw) and a translation. */
function uprightFrame(out: Float32Array, o: number, yaw: number, x: number, y: number, z: number): void {
  for (let k = 0; k < 52; k++) { out.fill(0, o + 6 * k, o + 6 * k + 6); out[o + 6 * k] = 1; out[o + 6 * k + 4] = 1; }
  const c = Math.cos(yaw), s = Math.sin(yaw);
  // Rx(90) = [[1,0,0],[0,0,-1],[0,1,0]]; Rz * Rx rows: [c, 0, s], [s, 0, -c], [0, 1, 0]
  out[o] = c; out[o + 1] = 0; out[o + 2] = s; out[o + 3] = s; out[o + 4] = 0; out[o + 5] = -c;
  out[o + 312] = x; out[o + 313] = y; out[o + 314] = z;
}

/**
 * A deterministic fake model: ACTOR walks along a direction set by its label and noise; MACVAE
 * holds the canonical last frame of `prev` and drifts forward by 1 cm per frame plus a bit of noise.
 * It records every batch.
 */
class FakeRunner implements StepRunner {
  macvaeCalls: MacvaeBatch[] = [];
  actorCalls: ActorBatch[] = [];
  failNext = 0;
  async actor(b: ActorBatch): Promise<Float32Array> {
    this.actorCalls.push(b);
    const out = new Float32Array(b.batch * W * F);
    const D = b.z.length / b.batch;
    for (let i = 0; i < b.batch; i++) {
      const yaw = 0.7 + b.action[i] * 0.3 + b.z[i * D] * 0.1;
      for (let j = 0; j < b.length[i]; j++) uprightFrame(out, (i * W + j) * F, yaw, 0.02 * j * Math.cos(yaw), 0.02 * j * Math.sin(yaw), 0.95);
    }
    return out;
  }
  async macvae(b: MacvaeBatch): Promise<Float32Array> {
    this.macvaeCalls.push(b);
    if (this.failNext > 0) { this.failNext--; throw new Error('fake: model step failed'); }
    const out = new Float32Array(b.batch * W * F);
    const D = b.zC.length / b.batch;
    for (let i = 0; i < b.batch; i++) {
      const last = (i * W + b.prevLen[i] - 1) * F;
      for (let j = 0; j < b.transLen[i] + b.currLen[i]; j++) {
        const o = (i * W + j) * F;
        out.set(b.prev.subarray(last, last + F), o);
        out[o + 312] += 0.01 * (j + 1) + 0.001 * b.zC[i * D] + 0.0001 * b.action[i];
      }
    }
    return out;
  }
}

const m = validateManifest(rawManifest());
const noActor = validateManifest(rawManifest({ models: (rawManifest().models as unknown[]).slice(0, 1) }));

function timeline(labels: string[], man: Manifest = m): Timeline {
  let t = emptyTimeline(man.id);
  labels.forEach((l, i) => {
    t = applyEdit(t, { kind: 'insert', index: t.segments.length, segment: newSegment(t, man, l, 100 + i) }).timeline;
  });
  return t;
}

/** Runs the loop on a timeline until idle; returns the emitted steps. */
function runLoop(loop: MultiActLoop, t: Timeline, log: { steps: number[]; resets: number[] }): Promise<void> {
  return new Promise((resolve) => {
    (loop as unknown as { events: { idle?: () => void } }).events.idle = resolve;
    loop.setTimeline(t);
    void log;
  });
}

/** A StepStore in memory (what IndexedDB keeps across visits, core/stepStore; e2e appStoredSteps). */
class MemoryStore implements StepStore {
  readonly records = new Map<string, StepResult>();
  gets = 0;
  fail = false;
  async get(key: string) { this.gets++; if (this.fail) throw new Error('the store is broken'); return this.records.get(key); }
  async put(r: StepResult) { if (this.fail) throw new Error('the store is broken'); this.records.set(r.key, structuredClone(r)); }
}

function makeLoop(runner: StepRunner, man: Manifest = m, store: StepStore | null = null) {
  const log = { steps: [] as number[], resets: [] as number[], states: [] as string[], results: [] as StepResult[] };
  const loop = new MultiActLoop(runner, man, {
    step: (i, r) => { log.steps.push(i); log.results[i] = r; log.results.length = i + 1; },
    reset: (k) => log.resets.push(k),
    state: (id, s, e) => log.states.push(`${id}:${s}${e ? `:${e.message}` : ''}`),
  }, { store });
  return { loop, log, run: (t: Timeline) => runLoop(loop, t, log) };
}

describe('multiact loop', () => {
  it('first step by ACTOR, later steps by MACVAE with the contract inputs', async () => {
    const runner = new FakeRunner();
    const { loop, log, run } = makeLoop(runner);
    const t = timeline(['walk', 'wave', 'kick']);
    await run(t);
    expect(log.steps).toEqual([0, 1, 2]);
    expect(runner.actorCalls.length).toBe(1);
    expect(runner.actorCalls[0]).toMatchObject({ batch: 1, action: [0], style: [0], length: [40] });
    expect(Array.from(runner.actorCalls[0].z)).toEqual(Array.from(normals(100, 8)));
    expect(runner.macvaeCalls.length).toBe(2);
    const b = runner.macvaeCalls[0];
    // wave: l_t 8, l_c 30; previous action has 40 frames; 120 - 38 = 82 > 40 -> all 40.
    expect(b).toMatchObject({ prevLen: [40], transLen: [8], currLen: [30], action: [1], style: [0] });
    const z = normals(101, 16);
    expect(Array.from(b.zP)).toEqual(Array.from(z.subarray(0, 8)));
    expect(Array.from(b.zC)).toEqual(Array.from(z.subarray(8)));
    // Face-front: the anchor (last valid prev frame) is at the origin with no yaw; pitch/roll kept.
    const a = 39 * F;
    expect(Math.abs(b.prev[a + 312]) + Math.abs(b.prev[a + 313]) + Math.abs(b.prev[a + 314])).toBeLessThan(1e-5);
    expect(b.prev[a + 3]).toBeCloseTo(0, 5); // R10 = sin(yaw) cos(pitch) = 0
    expect(b.prev[a + 5]).toBeCloseTo(-1, 5); // the upright lean of Rx(90) stays
    expect(b.prev.subarray(40 * F).every((v) => v === 0)).toBe(true); // zero beyond prev_len
    const results = loop.results();
    expect(results.map((r) => [r.transLen, r.currLen])).toEqual([[0, 40], [8, 30], [10, 25]]);
    expect(assemble(results).length).toBe((40 + 38 + 35) * F);
  });

  it('uncanonicalizes back into the world: each step continues where the last one ended', async () => {
    const runner = new FakeRunner();
    const { loop, run } = makeLoop(runner);
    await run(timeline(['walk', 'wave', 'kick', 'jump']));
    const r = loop.results();
    for (let k = 1; k < r.length; k++) {
      const prev = r[k - 1].action;
      const end = prev.length - F;
      const first = r[k].transition;
      // Same orientation as the previous last frame (the fake holds it) ...
      for (let c = 0; c < 6; c++) expect(first[c]).toBeCloseTo(prev[end + c], 5);
      // ... and 1 cm further along the body's canonical x, i.e. its heading in the world.
      const dx = first[312] - prev[end + 312], dy = first[313] - prev[end + 313], dz = first[314] - prev[end + 314];
      expect(Math.hypot(dx, dy)).toBeGreaterThan(0.005);
      expect(Math.hypot(dx, dy)).toBeLessThan(0.02);
      expect(Math.abs(dz)).toBeLessThan(1e-5); // stays on the ground plane height
    }
  });

  it('uses the last W - l_t - l_c frames of a long previous action', async () => {
    const runner = new FakeRunner();
    const { run } = makeLoop(runner);
    let t = timeline(['walk', 'wave']);
    t = applyEdit(t, { kind: 'update', id: 's1', patch: { duration: 100 } }).timeline;
    t = applyEdit(t, { kind: 'update', id: 's2', patch: { duration: 60, transition: 20 } }).timeline;
    await run(t);
    expect(runner.macvaeCalls[0]).toMatchObject({ prevLen: [40], transLen: [20], currLen: [60] });
  });

  it('editing chip k regenerates from k onward only; undoing it reuses the cache', async () => {
    const runner = new FakeRunner();
    const { loop, log, run } = makeLoop(runner);
    const t = timeline(['walk', 'wave', 'kick', 'jump']);
    await run(t);
    const before = loop.results().map((r) => r.action.slice());
    expect(runner.macvaeCalls.length).toBe(3);
    const edited = applyEdit(t, { kind: 'update', id: 's3', patch: { seed: 999 } }).timeline; // "resample" chip 3
    await run(edited);
    expect(log.resets).toEqual([2]);
    expect(runner.actorCalls.length).toBe(1);
    expect(runner.macvaeCalls.length).toBe(5); // steps 2 and 3 again
    const after = loop.results();
    expect(after[1].action).toEqual(before[1]);
    expect(after[2].action).not.toEqual(before[2]);
    await run(t);
    expect(runner.macvaeCalls.length).toBe(5); // all cached
    expect(loop.results().map((r) => r.action)).toEqual(before);
  });

  it('a later loop on the same store shows the stored steps without the model, frame for frame', async () => {
    const store = new MemoryStore();
    const t = timeline(['walk', 'wave', 'kick']);
    const first = new FakeRunner();
    const a = makeLoop(first, m, store);
    await a.run(t);
    await new Promise((r) => setTimeout(r, 0)); // (puts are not awaited by the loop)
    expect(store.records.size).toBe(3);
    expect(a.loop.storedSteps).toBe(0);
    const second = new FakeRunner();
    const b = makeLoop(second, m, store);
    await b.run(t);
    expect(second.actorCalls.length + second.macvaeCalls.length).toBe(0);
    expect(b.loop.storedSteps).toBe(3);
    expect(b.log.results.map((r) => r.stored)).toEqual([true, true, true]);
    expect(assemble(b.loop.results())).toEqual(assemble(a.loop.results()));
    // an edit of chip 2 misses from there on: the model runs for steps 1 and 2 only
    await b.run(applyEdit(t, { kind: 'update', id: 's2', patch: { seed: 4242 } }).timeline);
    expect(second.actorCalls.length).toBe(0);
    expect(second.macvaeCalls.length).toBe(2);
  });

  it('a stored step that does not fit is not used, and a failing store is a miss', async () => {
    const store = new MemoryStore();
    const t = timeline(['walk', 'wave']);
    const a = makeLoop(new FakeRunner(), m, store);
    await a.run(t);
    await new Promise((r) => setTimeout(r, 0));
    const [k0, k1] = prefixKeys(t, m);
    const good = store.records.get(k1)!;
    const spec = stepSpec(t.segments[1], m, 1);
    expect(storedStepProblem(good, k1, spec)).toBeNull();
    expect(storedStepProblem(undefined, k1, spec)).toBe('none stored');
    expect(storedStepProblem(good, k0, spec)).toMatch(/^key /);
    expect(storedStepProblem({ ...good, seed: good.seed + 1 }, k1, spec)).toMatch(/seed/);
    expect(storedStepProblem({ ...good, action: good.action.slice(1) }, k1, spec)).toMatch(/frame arrays/);
    const nan = good.action.slice(); nan[7] = NaN;
    expect(storedStepProblem({ ...good, action: nan }, k1, spec)).toBe('a non-finite value at 7');
    // a corrupt record: the model runs for that step, and its result replaces the record
    store.records.set(k1, { ...good, action: nan });
    const runner = new FakeRunner();
    const b = makeLoop(runner, m, store);
    await b.run(t);
    expect(runner.actorCalls.length).toBe(0);
    expect(runner.macvaeCalls.length).toBe(1);
    expect(b.log.results.map((r) => !!r.stored)).toEqual([true, false]);
    await new Promise((r) => setTimeout(r, 0));
    expect(storedStepProblem(store.records.get(k1), k1, spec)).toBeNull();
    // a store that throws: every step is generated, nothing fails
    store.fail = true;
    const runner2 = new FakeRunner();
    const c = makeLoop(runner2, m, store);
    await c.run(t);
    expect(runner2.actorCalls.length + runner2.macvaeCalls.length).toBe(2);
    expect(c.log.states.some((s) => s.includes('error'))).toBe(false);
    expect(assemble(c.loop.results())).toEqual(assemble(a.loop.results()));
  });

  it('prefix keys depend on the prefix only', () => {
    const a = prefixKeys(timeline(['walk', 'wave', 'kick']), m);
    const b = prefixKeys(applyEdit(timeline(['walk', 'wave', 'kick']), { kind: 'update', id: 's2', patch: { duration: 31 } }).timeline, m);
    expect(b[0]).toBe(a[0]);
    expect(b[1]).not.toBe(a[1]);
    expect(b[2]).not.toBe(a[2]);
    const c = prefixKeys(applyEdit(timeline(['walk', 'wave', 'kick']), { kind: 'move', id: 's3', to: 0 }).timeline, m);
    expect(c[0]).not.toBe(a[0]);
  });

  it('is deterministic: two fresh loops give identical frames', async () => {
    const t = timeline(['walk', 'kick', 'wave']);
    const one = makeLoop(new FakeRunner());
    const two = makeLoop(new FakeRunner());
    await one.run(t);
    await two.run(t);
    expect(assemble(one.loop.results())).toEqual(assemble(two.loop.results()));
  });

  it('alternatives: a batch of N from derived seeds; each equals a single run with its seed', async () => {
    const runner = new FakeRunner();
    const { loop, run } = makeLoop(runner);
    const t = timeline(['walk', 'wave', 'kick']);
    await run(t);
    const alts = await loop.alternatives(1, 4);
    expect(alts.length).toBe(4);
    expect(runner.macvaeCalls.at(-1)!.batch).toBe(4);
    expect(new Set(alts.map((a) => a.seed)).size).toBe(4);
    const pick = alts[2];
    const prev = loop.results()[0].action;
    const [single] = await runStep(runner, m, stepSpec({ ...t.segments[1], seed: pick.seed }, m, 1), prev, [pick.seed], 'x');
    expect(single.action).toEqual(pick.action);
    await expect(loop.alternatives(5, 2)).rejects.toThrow(/no step 5/);
  });

  it('canonicalizes S_p as the macvae config says: face_front_xy keeps the height, face_front subtracts it', async () => {
    const prev = new Float32Array(10 * F);
    for (let j = 0; j < 10; j++) uprightFrame(prev, j * F, 0.4, 1 + 0.02 * j, 2, 0.93);
    const withCanon = (canon?: string) => {
      const raw = rawManifest();
      const models = (raw.models as Record<string, unknown>[]).map((e) => (e.kind === 'macvae' && canon ? { ...e, config: { canon } } : e));
      return validateManifest(rawManifest({ models }));
    };
    for (const [canon, z] of [[undefined, 0], ['face_front', 0], ['face_front_xy', 0.93]] as const) {
      const man = withCanon(canon);
      const runner = new FakeRunner();
      const t = timeline(['walk', 'wave'], man);
      const [res] = await runStep(runner, man, stepSpec(t.segments[1], man, 1), prev, [7], 'k');
      const b = runner.macvaeCalls[0];
      const last = (b.prevLen[0] - 1) * F;
      expect(b.prev[last + 314]).toBeCloseTo(z, 5);
      expect(b.prev[last + 312]).toBeCloseTo(0, 5);
      // uncanonicalized with the same origin: the first generated frame is back at the world height
      expect(res.transition[314]).toBeCloseTo(0.93, 5);
    }
    const bad = withCanon('upright');
    await expect(runStep(new FakeRunner(), bad, stepSpec(timeline(['walk', 'wave'], bad).segments[1], bad, 1), prev, [7], 'k'))
      .rejects.toThrow(/canonicalizerFor: canon must be/);
  });

  it('reports a failing step as an error state, keeps earlier steps, and retries', async () => {
    const runner = new FakeRunner();
    runner.failNext = 1;
    const { loop, log } = makeLoop(runner);
    loop.setTimeline(timeline(['walk', 'wave', 'kick']));
    await new Promise((r) => setTimeout(r, 20));
    expect(log.states).toContain('s2:error:fake: model step failed');
    expect(loop.results().length).toBe(1);
    expect(loop.isIdle()).toBe(false);
    await new Promise<void>((resolve) => { (loop as unknown as { events: { idle?: () => void } }).events.idle = resolve; loop.retry(); });
    expect(loop.results().length).toBe(3);
  });

  it('a bundle without ACTOR starts from the neutral pose with MACVAE', async () => {
    const runner = new FakeRunner();
    const { loop, run } = makeLoop(runner, noActor);
    await run(timeline(['walk', 'wave'], noActor));
    expect(runner.actorCalls.length).toBe(0);
    expect(runner.macvaeCalls[0]).toMatchObject({ prevLen: [4], transLen: [10], currLen: [40] });
    const r = loop.results();
    expect(r[0].transLen).toBe(10);
    // Neutral pose is canonical (at the origin, no yaw): the world output starts at its root.
    expect(r[0].transition[314]).toBeCloseTo(0.95, 5);
  });

  it('rejects model output of the wrong size or with NaN', async () => {
    const bad: StepRunner = { actor: async () => new Float32Array(10), macvae: async () => new Float32Array(W * F).fill(NaN) };
    const seg = timeline(['walk'])!.segments[0];
    await expect(runStep(bad, m, stepSpec(seg, m, 0), null, [1], 'k')).rejects.toThrow(/output has 10 values, expected 1 x 120 x 315/);
    await expect(runStep(bad, noActor, stepSpec(seg, noActor, 0), null, [1], 'k')).rejects.toThrow(/NaN at 0 is not finite/);
  });
});
