import { describe, expect, it } from 'vitest';
import { FRAME_DIM, restFrame } from '../../../src/core/frame';
import { MotionPlayer } from '../../../src/viewer/MotionPlayer';

function frames(n: number): Float32Array {
  const out = new Float32Array(n * FRAME_DIM);
  for (let f = 0; f < n; f++) restFrame(out, f * FRAME_DIM, f * 0.1, 0, 0.9);
  return out;
}

describe('MotionPlayer', () => {
  it('runs at 20 fps whatever the display rate', () => {
    const a = new MotionPlayer({ loop: false }), b = new MotionPlayer({ loop: false });
    a.setFrames(frames(100)); b.setFrames(frames(100));
    a.play(); b.play();
    for (let i = 0; i < 144; i++) a.advance(1 / 144); // 1 s at 144 Hz
    for (let i = 0; i < 24; i++) b.advance(1 / 24); // 1 s at 24 Hz
    expect(a.position).toBeCloseTo(20, 6);
    expect(b.position).toBeCloseTo(20, 6);
    expect(a.frame).toBe(20);
    expect(a.time).toBeCloseTo(1, 6);
  });

  it('emits one frame event per frame shown and respects speed', () => {
    const p = new MotionPlayer({ loop: false, speed: 2 });
    p.setFrames(frames(100));
    const seen: number[] = [];
    p.on('frame', (d) => seen.push(d.frame));
    p.play();
    for (let i = 0; i < 60; i++) p.advance(1 / 120); // 0.5 s at 2x = 20 frames
    expect(p.frame).toBe(20);
    expect(seen[seen.length - 1]).toBe(20);
    expect(new Set(seen).size).toBe(seen.length); // no duplicates
  });

  it('loops back to frame 0 after the last frame', () => {
    const p = new MotionPlayer({ loop: true });
    p.setFrames(frames(10));
    p.play();
    p.advance(0.5); // 10 frames -> wraps to 0
    expect(p.frame).toBe(0);
    p.advance(0.125); // 2.5 frames
    expect(p.frame).toBe(2);
  });

  it('without loop holds the last frame, fires ended once, resumes when frames are appended', () => {
    const p = new MotionPlayer({ loop: false });
    p.setFrames(frames(10));
    let ended = 0;
    p.on('ended', () => ended++);
    p.play();
    p.advance(1); p.advance(1);
    expect(p.frame).toBe(9);
    expect(ended).toBe(1);
    expect(p.playing).toBe(true);
    expect(p.atEnd).toBe(true);
    p.append(frames(10));
    expect(p.numFrames).toBe(20);
    expect(p.frame).toBe(9); // appending does not restart
    p.advance(0.25);
    expect(p.frame).toBe(14);
    // Appended data landed after the old frames.
    expect(p.frames[14 * FRAME_DIM + 312]).toBeCloseTo(0.4, 6);
  });

  it('toggle at the end (loop off) restarts instead of pausing', () => {
    const p = new MotionPlayer({ loop: false });
    p.setFrames(frames(10));
    p.play(); p.advance(2);
    expect(p.atEnd).toBe(true);
    p.toggle();
    expect(p.playing).toBe(true);
    expect(p.frame).toBe(0);
    p.toggle();
    expect(p.playing).toBe(false);
  });

  it('append keeps the clock and grows the buffer geometrically', () => {
    const p = new MotionPlayer();
    p.setFrames(frames(4));
    p.play(); p.advance(0.1);
    const before = p.position;
    let buf = p.frames;
    let reallocations = 0;
    for (let i = 0; i < 64; i++) { p.append(frames(1)); if (p.frames !== buf) { reallocations++; buf = p.frames; } }
    expect(p.numFrames).toBe(68);
    expect(p.position).toBeCloseTo(before, 9);
    expect(reallocations).toBeLessThanOrEqual(5);
  });

  it('seek clamps, step pauses and wraps with loop, play at end restarts', () => {
    const p = new MotionPlayer({ loop: true });
    p.setFrames(frames(10));
    p.seek(50); expect(p.frame).toBe(9);
    p.seek(-3); expect(p.frame).toBe(0);
    p.play(); p.step(-1);
    expect(p.playing).toBe(false);
    expect(p.frame).toBe(9);
    p.loop = false; p.step(1); expect(p.frame).toBe(9);
    p.play(); expect(p.frame).toBe(0);
  });

  it('blend weights follow the fractional position and cut at the loop seam', () => {
    const p = new MotionPlayer({ loop: true });
    p.setFrames(frames(10));
    const out = [0, 0, 0];
    p.seek(3.25); p.blendFrames(out); expect(out).toEqual([3, 4, 0.25]);
    p.seek(9); p.play(); p.advance(0.025); p.blendFrames(out); expect(out).toEqual([9, 9, 0]);
  });

  it('a loop range keeps playback inside [start, end) over wraps, whatever loop says', () => {
    const p = new MotionPlayer({ loop: false });
    p.setFrames(frames(100));
    p.seek(5);
    p.setRange(40, 60);
    expect(p.frame).toBe(40); // (a frame outside the new range moves to its start)
    expect(p.range).toEqual([40, 60]);
    p.play();
    const seen = new Set<number>();
    let wraps = 0, last = p.frame;
    for (let i = 0; i < 200; i++) { // 200 x 1/60 s = 3.3 s = 66 frames: three passes
      p.advance(1 / 60);
      if (p.frame < last) wraps++;
      last = p.frame;
      seen.add(p.frame);
    }
    expect(wraps).toBeGreaterThanOrEqual(2);
    expect(Math.min(...seen)).toBe(40);
    expect(Math.max(...seen)).toBe(59);
    expect(p.playing).toBe(true);
    expect(p.atEnd).toBe(false);
    // the blend cuts at the range's end (frame 60 belongs to the next chip)
    const out = [0, 0, 0];
    p.seek(59.5); p.blendFrames(out); expect(out).toEqual([59, 59, 0]);
    // a seek away from the range: playing goes back into it
    p.seek(80); p.advance(0.01); expect(p.frame).toBe(40);
    // steps wrap inside the range
    p.seek(59); p.step(1); expect(p.frame).toBe(40);
    p.step(-1); expect(p.frame).toBe(59);
    // no range: the whole motion again (loop off: holds the last frame)
    p.setRange(null);
    expect(p.range).toBeNull();
    p.seek(98); p.play(); p.advance(1); expect(p.frame).toBe(99);
  });

  it('a loop range past the generated frames waits for them, and ends where they end', () => {
    const p = new MotionPlayer({ loop: true });
    p.setFrames(frames(30));
    p.setRange(40, 60);
    expect(p.frame).toBe(0); // (nothing to loop yet: untouched)
    p.play();
    for (let i = 0; i < 30; i++) p.advance(0.05);
    expect(p.frame).toBeLessThan(30);
    p.append(frames(20)); // frames 30..49: the range now holds [40, 50)
    p.advance(0.05);
    expect(p.frame).toBe(40);
    const seen = new Set<number>();
    for (let i = 0; i < 40; i++) { p.advance(0.05); seen.add(p.frame); }
    expect(Math.min(...seen)).toBe(40);
    expect(Math.max(...seen)).toBe(49);
    expect(() => p.setRange(5, 5)).toThrow(/MotionPlayer.setRange: need integers 0 <= start < end, got \[5, 5\)/);
    expect(() => p.setRange(1.5, 4)).toThrow(/MotionPlayer.setRange/);
  });

  it('rejects bad input with a message naming the module and value', () => {
    const p = new MotionPlayer();
    expect(() => p.setFrames(new Float32Array(316))).toThrow(/MotionPlayer.setFrames: frames length 316/);
    const nan = frames(2); nan[FRAME_DIM + 7] = NaN;
    expect(() => p.append(nan)).toThrow(/MotionPlayer.append: frame 1 value 7 is NaN/);
    const zero = frames(1); zero.fill(0, 12, 18);
    expect(() => p.setFrames(zero)).toThrow(/frame 0 rotation slot 2 is a degenerate 6D/);
    expect(() => (p.speed = 0)).toThrow(/MotionPlayer: speed/);
    expect(() => p.advance(-1)).toThrow(/MotionPlayer.advance: dt/);
    expect(p.numFrames).toBe(0);
  });

  it('never names a frame past the last one, within rounding of the end (loop and range)', () => {
    // A position a hair below the end (42.999999999 of 43 frames) rounded up to frame 43: the viewer
    // then read one frame past the player's buffer and threw "6D row has norm NaN at offset 13545"
    // (43 * 315, CI of stop 25, the phone test). Reached by an advance that ends just short of the end.
    const hair = (1 - 1e-9) / 20; // one frame period less 1e-9 frames, at 20 fps
    const out = [0, 0, 0];
    const loop = new MotionPlayer({ loop: true });
    loop.setFrames(frames(43));
    loop.seek(42); loop.play(); loop.advance(hair);
    loop.blendFrames(out);
    expect(loop.frame).toBeLessThan(43);
    expect(out[0]).toBeLessThan(43);
    expect(out[1]).toBeLessThan(43);
    for (let i = 0; i < 2000; i++) { // many periods at odd display rates: always inside [0, 43)
      loop.advance(i % 3 === 0 ? 1 / 60 : i % 3 === 1 ? hair : 0.0173);
      loop.blendFrames(out);
      expect(loop.frame >= 0 && loop.frame < 43 && out[0] < 43 && out[1] < 43).toBe(true);
    }
    const ranged = new MotionPlayer({ loop: false });
    ranged.setFrames(frames(60));
    ranged.setRange(40, 50);
    ranged.seek(49); ranged.play(); ranged.advance(hair);
    ranged.blendFrames(out);
    expect(ranged.frame).toBeGreaterThanOrEqual(40);
    expect(ranged.frame).toBeLessThan(50);
    expect(out[1]).toBeLessThan(50);
    const clamp = new MotionPlayer({ loop: true }); // the end of the motion ends the range
    clamp.setFrames(frames(43));
    clamp.setRange(30, 80);
    clamp.seek(42); clamp.play(); clamp.advance(hair);
    expect(clamp.frame).toBeLessThan(43);
  });
});
