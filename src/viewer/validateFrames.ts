import { FRAME_DIM, NUM_ROTATIONS } from '../core/frame';

/**
 * Checks a block of 315-d frames before it reaches the render loop: a Float32Array whose length is a
 * multiple of 315, every value finite, both 6D rows of every rotation non-zero and not parallel.
 * Returns the number of frames; throws naming `where` and the first bad frame / slot.
 */
export function validateFrames(frames: Float32Array, where: string): number {
  if (!(frames instanceof Float32Array)) {
    throw new TypeError(`${where}: frames must be a Float32Array, got ${Object.prototype.toString.call(frames)}`);
  }
  if (frames.length % FRAME_DIM !== 0) {
    throw new RangeError(`${where}: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
  }
  const n = frames.length / FRAME_DIM;
  for (let f = 0; f < n; f++) {
    const base = f * FRAME_DIM;
    for (let k = 0; k < FRAME_DIM; k++) {
      const v = frames[base + k];
      if (!Number.isFinite(v)) throw new RangeError(`${where}: frame ${f} value ${k} is ${v} (not finite)`);
    }
    for (let j = 0; j < NUM_ROTATIONS; j++) {
      const o = base + 6 * j;
      const a0 = frames[o], a1 = frames[o + 1], a2 = frames[o + 2];
      const b0 = frames[o + 3], b1 = frames[o + 4], b2 = frames[o + 5];
      const na = Math.hypot(a0, a1, a2), nb = Math.hypot(b0, b1, b2);
      const cross = Math.hypot(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0);
      if (na < 1e-6 || nb < 1e-6 || cross < 1e-6 * na * nb) {
        const vals = Array.from(frames.subarray(o, o + 6), (v) => v.toFixed(4)).join(', ');
        throw new RangeError(`${where}: frame ${f} rotation slot ${j} is a degenerate 6D [${vals}]`);
      }
    }
  }
  return n;
}
