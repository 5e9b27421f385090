/** Test helper: constructed motions for the finishing tests, on the shipped body's skeleton. */
import fs from 'node:fs';
import { parseBodyAsset } from '../../../src/core/bodyAsset';
import { FRAME_DIM, TRANS_OFFSET, axisAngleToFrame } from '../../../src/core/frame';
import { motionJointPositions } from '../../../src/core/kinematics';
import { PARENTS } from '../../../src/core/skeleton';
import { finishBodyOf, type FinishBody } from '../../../src/core/finish/finishMotion';

export const BODY_PATH = 'public/models/body.bin';
const body = parseBodyAsset(new Uint8Array(fs.readFileSync(BODY_PATH)));
export const FINISH_BODY: FinishBody = finishBodyOf(body);
export const SKEL = { parents: Int32Array.from(PARENTS), restJoints: body.restJoints };

/** A pose: axis-angle per rotation slot (slot 0 = global orientation), 156 values. */
export function pose(bend = 0): Float64Array {
  const p = new Float64Array(156);
  p[0] = Math.PI / 2; // body Y up -> world Z up
  for (const hip of [1, 2]) p[3 * hip] = -bend; // thighs forward
  for (const knee of [4, 5]) p[3 * knee] = 2 * bend; // shins back
  for (const ankle of [7, 8]) p[3 * ankle] = -bend; // feet flat
  return p;
}

/** T frames of one pose at root translations trans(t) (3 each). */
export function motion(T: number, p: (t: number) => Float64Array, trans: (t: number) => [number, number, number]): Float32Array {
  const out = new Float32Array(T * FRAME_DIM);
  for (let t = 0; t < T; t++) axisAngleToFrame(p(t), 0, trans(t), 0, out, t * FRAME_DIM);
  return out;
}

/** Root height that puts the lowest foot-joint sole of a pose on z = 0. */
export function standingHeight(p: Float64Array): number {
  const f = motion(1, () => p, () => [0, 0, 0]);
  const pos = motionJointPositions(SKEL, f);
  let low = Infinity;
  for (const j of [7, 8, 10, 11]) low = Math.min(low, pos[3 * j + 2] - (body.restJoints[3 * j + 1] - FINISH_BODY.soleY));
  return -low;
}

/** Joint positions (T*52*3) of frames. */
export function joints(frames: Float32Array): Float32Array {
  return motionJointPositions(SKEL, frames);
}

/** Lowest sole height of the foot joints at frame t. */
export function lowestSole(pos: Float32Array, t: number): number {
  let low = Infinity;
  for (const j of [7, 8, 10, 11]) low = Math.min(low, pos[t * 156 + 3 * j + 2] - (body.restJoints[3 * j + 1] - FINISH_BODY.soleY));
  return low;
}

export function rootZ(frames: Float32Array, t: number): number {
  return frames[t * FRAME_DIM + TRANS_OFFSET + 2];
}
