import { describe, expect, it } from 'vitest';
import { wasmThreads } from '../../../src/worker/wasmThreads';

describe('wasmThreads (the worker\'s rule, also the bench page\'s default)', () => {
  it('one thread without cross-origin isolation, whatever the cores', () => {
    for (const cores of [undefined, 1, 2, 8, 64]) expect(wasmThreads(false, cores)).toBe(1);
  });

  it('isolated: 1 on <= 2 cores (or unknown), else half the cores, at most 4', () => {
    expect([undefined, 0, 1, 2, 3, 4, 6, 8, 9, 16].map((c) => wasmThreads(true, c))).toEqual([1, 1, 1, 1, 1, 2, 3, 4, 4, 4]);
  });
});
