/** A motion: `numFrames` 315-d frames (frame.ts layout) sampled at `fps`. */
import { FRAME_DIM } from './frame';

export interface Motion {
  fps: number;
  numFrames: number;
  /** numFrames * 315 values. */
  frames: Float32Array;
}

/** Builds a Motion after checking that the arrays agree; throws naming the bad value. */
export function makeMotion(frames: Float32Array, fps: number, where = 'motion.makeMotion'): Motion {
  if (!(Number.isFinite(fps) && fps > 0)) throw new Error(`${where}: fps ${fps} must be a positive number`);
  if (frames.length % FRAME_DIM !== 0) {
    throw new Error(`${where}: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
  }
  return { fps, numFrames: frames.length / FRAME_DIM, frames };
}

/** Throws unless `m` is a consistent Motion. */
export function validateMotion(m: Motion, where: string): void {
  if (!(Number.isFinite(m.fps) && m.fps > 0)) throw new Error(`${where}: fps ${m.fps} must be a positive number`);
  if (!Number.isInteger(m.numFrames) || m.numFrames < 0 || m.frames.length !== m.numFrames * FRAME_DIM) {
    throw new Error(`${where}: numFrames ${m.numFrames} disagrees with frames length ${m.frames.length} (${FRAME_DIM} per frame)`);
  }
}

/** Frames [start, end) as a new Motion (copy). */
export function sliceMotion(m: Motion, start: number, end: number): Motion {
  if (!(Number.isInteger(start) && Number.isInteger(end) && 0 <= start && start <= end && end <= m.numFrames)) {
    throw new Error(`motion.sliceMotion: range [${start}, ${end}) outside [0, ${m.numFrames}]`);
  }
  return { fps: m.fps, numFrames: end - start, frames: m.frames.slice(start * FRAME_DIM, end * FRAME_DIM) };
}

/** Concatenates motions of the same fps. */
export function concatMotions(parts: readonly Motion[]): Motion {
  if (parts.length === 0) throw new Error('motion.concatMotions: no motions given');
  const fps = parts[0].fps;
  let n = 0;
  parts.forEach((p, i) => {
    if (p.fps !== fps) throw new Error(`motion.concatMotions: part ${i} has fps ${p.fps}, part 0 has ${fps}`);
    n += p.numFrames;
  });
  const frames = new Float32Array(n * FRAME_DIM);
  let o = 0;
  for (const p of parts) { frames.set(p.frames, o); o += p.frames.length; }
  return { fps, numFrames: n, frames };
}
