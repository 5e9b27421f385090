import { describe, expect, it } from 'vitest';
import { validateManifest } from '../../../src/core/manifest';
import { bundleScope, IdbStepStore } from '../../../src/core/stepStore';
import { rawManifest } from './testManifest';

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
    await expect(s.put({ key: 'k', transition: new Float32Array(0), action: new Float32Array(0), transLen: 0, currLen: 0, seed: 0, ms: 0 })).rejects.toThrow(/no IndexedDB/);
  });
});
