/**
 * Resampling a motion to another frame rate: rotations by quaternion slerp (shortest arc),
 * translation linearly. Output frame k sits at time k / fps; the last one at or before the
 * source's last frame time (N - 1) / sourceFps.
 */
import { FRAME_DIM, NUM_ROTATIONS, TRANS_OFFSET } from './frame';
import { type Motion, validateMotion } from './motion';
import { matrixTo6d, matrixToQuat, quatSlerp, quatToMatrix, rot6dToMatrix } from './rotations';

/** Returns a new Motion at `fps`; throws on a non-positive fps or an inconsistent motion. */
export function resampleMotion(motion: Motion, fps: number): Motion {
  const where = 'resample.resampleMotion';
  validateMotion(motion, where);
  if (!(Number.isFinite(fps) && fps > 0)) throw new Error(`${where}: target fps ${fps} must be a positive number`);
  const N = motion.numFrames, src = motion.frames;
  if (N === 0) return { fps, numFrames: 0, frames: new Float32Array(0) };
  const duration = (N - 1) / motion.fps;
  const M = Math.floor(duration * fps + 1e-6) + 1;
  const quats = new Float64Array(N * NUM_ROTATIONS * 4);
  const m = new Float64Array(9), q = new Float64Array(4);
  for (let t = 0; t < N; t++) {
    for (let k = 0; k < NUM_ROTATIONS; k++) {
      rot6dToMatrix(src, t * FRAME_DIM + 6 * k, m, 0);
      matrixToQuat(m, 0, quats, 4 * (t * NUM_ROTATIONS + k));
    }
  }
  const out = new Float32Array(M * FRAME_DIM);
  for (let i = 0; i < M; i++) {
    const s = Math.min((i * motion.fps) / fps, N - 1);
    const i0 = Math.min(Math.floor(s + 1e-9), N - 1);
    const i1 = Math.min(i0 + 1, N - 1);
    const u = Math.max(0, s - i0);
    const o = i * FRAME_DIM;
    for (let k = 0; k < NUM_ROTATIONS; k++) {
      quatSlerp(quats, 4 * (i0 * NUM_ROTATIONS + k), quats, 4 * (i1 * NUM_ROTATIONS + k), u, q, 0);
      quatToMatrix(q, 0, m, 0);
      matrixTo6d(m, 0, out, o + 6 * k);
    }
    for (let c = 0; c < 3; c++) {
      const a = src[i0 * FRAME_DIM + TRANS_OFFSET + c], b = src[i1 * FRAME_DIM + TRANS_OFFSET + c];
      out[o + TRANS_OFFSET + c] = a + (b - a) * u;
    }
  }
  return { fps, numFrames: M, frames: out };
}
