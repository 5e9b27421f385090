import { describe, expect, it } from 'vitest';
import { concatMotions, makeMotion, sliceMotion, validateMotion } from '../../../src/core/motion';

describe('motion', () => {
  const frames = new Float32Array(3 * 315).map((_, i) => i);
  it('builds, slices and concatenates', () => {
    const m = makeMotion(frames, 20);
    expect(m.numFrames).toBe(3);
    const s = sliceMotion(m, 1, 3);
    expect(s.numFrames).toBe(2);
    expect(s.frames[0]).toBe(315);
    const c = concatMotions([s, m]);
    expect(c.numFrames).toBe(5);
    expect(c.frames[2 * 315]).toBe(0);
  });
  it('rejects inconsistent motions by name', () => {
    expect(() => makeMotion(new Float32Array(10), 20)).toThrow(/motion\.makeMotion: frames length 10/);
    expect(() => makeMotion(frames, -1)).toThrow(/fps -1/);
    expect(() => validateMotion({ fps: 20, numFrames: 2, frames }, 'v')).toThrow(/v: numFrames 2 disagrees with frames length 945/);
    expect(() => sliceMotion(makeMotion(frames, 20), 2, 4)).toThrow(/range \[2, 4\) outside \[0, 3\]/);
    expect(() => concatMotions([makeMotion(frames, 20), makeMotion(frames, 30)])).toThrow(/part 1 has fps 30/);
  });
});
