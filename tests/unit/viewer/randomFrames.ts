import { axisAngleToFrame, FRAME_DIM } from '../../../src/core/frame';

/** A seeded linear congruential generator giving values in [-0.5, 0.5). */
export function lcg(seed: number): () => number {
  let s = seed >>> 0;
  return () => { s = (s * 1664525 + 1013904223) >>> 0; return s / 2 ** 32 - 0.5; };
}

/** Deterministic random frames: axis-angle up to ~1.2 rad per joint, translation within 1 m. */
export function randomFrames(n: number, seed: number): Float32Array {
  const rnd = lcg(seed);
  const out = new Float32Array(n * FRAME_DIM);
  const poses = new Float64Array(156), trans = new Float64Array(3);
  for (let f = 0; f < n; f++) {
    for (let k = 0; k < 156; k++) poses[k] = rnd() * 2.4;
    for (let k = 0; k < 3; k++) trans[k] = rnd() * 2;
    axisAngleToFrame(poses, 0, trans, 0, out, f * FRAME_DIM);
  }
  return out;
}
