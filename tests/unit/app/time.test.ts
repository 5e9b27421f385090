import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import { framesFromSeconds, framesNote, seconds } from '../../../src/app/time';

describe('seconds and frames', () => {
  it('formats frames as seconds, at most two decimals', () => {
    expect(seconds(40)).toBe('2 s');
    expect(seconds(41)).toBe('2.05 s');
    expect(seconds(8)).toBe('0.4 s');
    expect(seconds(0)).toBe('0 s');
    expect(seconds(1237, false)).toBe('61.85');
    expect(framesNote(1)).toBe('1 frame at 20 fps');
    expect(framesNote(40)).toBe('40 frames at 20 fps');
  });

  it('reads typed seconds back to the same frames', () => {
    expect(framesFromSeconds('2')).toBe(40);
    expect(framesFromSeconds(' 1,5 s')).toBe(30);
    expect(framesFromSeconds('0.07')).toBe(1);
    expect(framesFromSeconds('')).toBeNull();
    expect(framesFromSeconds('abc')).toBeNull();
    expect(framesFromSeconds('1e999')).toBeNull();
    fc.assert(fc.property(fc.integer({ min: 0, max: 100_000 }), (f) => framesFromSeconds(seconds(f)) === f));
  });
});
