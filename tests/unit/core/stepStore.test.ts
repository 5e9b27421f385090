import { IDBFactory } from 'fake-indexeddb';
import { describe, expect, it } from 'vitest';
import { validateManifest } from '../../../src/core/manifest';
import type { StepResult } from '../../../src/core/multiact';
import { bundleScope, IdbStepStore } from '../../../src/core/stepStore';
import { rawManifest } from './testManifest';

/** A step result of `n` action frames whose values say which step it is. */
function result(key: string, n = 3, v = 1): StepResult {
  const action = new Float32Array(n * 315).map((_, i) => v + i * 1e-3);
  return { key, transition: new Float32Array(315).fill(-v), action, transLen: 1, currLen: n, seed: 7, ms: 12.5 };
}

const tick = () => new Promise((r) => setTimeout(r, 2)); // distinct `at` times

describe('stepStore', () => {
  it('scopes stored steps by the bundle id and its models\' sha256: a retrained model misses', () => {
    const a = validateManifest(rawManifest());
    const raw = rawManifest();
    const models = (raw.models as { sha256: string }[]).map((e, i) => (i === 0 ? { ...e, sha256: 'f'.repeat(64) } : e));
    const b = validateManifest({ ...raw, models });
    expect(bundleScope(a)).toContain(a.id);
    expect(bundleScope(b)).not.toBe(bundleScope(a));
    expect(bundleScope(validateManifest(rawManifest()))).toBe(bundleScope(a));
  });

  it('refuses a bad limit, and without IndexedDB every call rejects naming the cause', async () => {
    expect(() => new IdbStepStore('s', 0, null)).toThrow(/limit must be a positive integer, got 0/);
    const s = new IdbStepStore('s', 4, null);
    await expect(s.get('k')).rejects.toThrow(/stepStore: this browser gives no IndexedDB/);
    await expect(s.put(result('k'))).rejects.toThrow(/no IndexedDB/);
  });

  it('gives back what was put, Float32Arrays and all, without the `stored` flag; another scope misses', async () => {
    const idb = new IDBFactory();
    const s = new IdbStepStore('bundle-a', 8, idb);
    await s.put({ ...result('k1', 4, 2), stored: true });
    const back = await new IdbStepStore('bundle-a', 8, idb).get('k1'); // a later visit: a new connection
    expect(back).toBeDefined();
    expect(back!.action).toBeInstanceOf(Float32Array);
    expect(Array.from(back!.action)).toEqual(Array.from(result('k1', 4, 2).action));
    expect(Array.from(back!.transition)).toEqual(Array.from(result('k1', 4, 2).transition));
    expect({ ...back!, action: null, transition: null }).toEqual({ key: 'k1', transLen: 1, currLen: 4, seed: 7, ms: 12.5, action: null, transition: null });
    expect(await new IdbStepStore('bundle-b', 8, idb).get('k1')).toBeUndefined();
    expect(await s.get('k2')).toBeUndefined();
  });

  it('keeps at most `limit` records over all scopes, deleting the oldest written first', async () => {
    const idb = new IDBFactory();
    const a = new IdbStepStore('a', 3, idb), b = new IdbStepStore('b', 3, idb);
    await a.put(result('k1')); await tick();
    await b.put(result('k2')); await tick();
    await a.put(result('k3')); await tick();
    await a.put(result('k1', 3, 5)); await tick(); // rewritten: now the newest
    await b.put(result('k4')); // over the limit: the oldest (b|k2) goes
    expect(await b.get('k2')).toBeUndefined();
    expect((await a.get('k1'))!.action[0]).toBeCloseTo(5);
    expect(await a.get('k3')).toBeDefined();
    expect(await b.get('k4')).toBeDefined();
    await a.put(result('k5')); // next oldest: a|k3
    expect(await a.get('k3')).toBeUndefined();
    expect(await a.get('k1')).toBeDefined();
    await a.clear();
    expect(await b.get('k4')).toBeUndefined();
  });
});
