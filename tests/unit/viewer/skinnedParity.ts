/** The three.js SkinnedBody posed and read back, as the SkinnedBody and PoseCorrectives tests compare it with the core. */
import { Vector3 } from 'three';
import type { SkinnedBody } from '../../../src/viewer/SkinnedBody';

/** Poses `sb` at frame f of `frames` and brings its world matrices and bone matrices up to date. */
export function showFrame(sb: SkinnedBody, frames: Float32Array, f: number): void {
  sb.applyFrame(frames, f);
  sb.mesh.updateMatrixWorld(true);
  sb.mesh.skeleton.update();
}

/** Largest |three.js skinned vertex - ref| over all vertices (ref: x, y, z of each vertex). */
export function worstVertexError(sb: SkinnedBody, ref: Float64Array): number {
  const v = new Vector3();
  let worst = 0;
  for (let i = 0; i < ref.length / 3; i++) {
    sb.mesh.getVertexPosition(i, v);
    worst = Math.max(worst, Math.abs(v.x - ref[3 * i]), Math.abs(v.y - ref[3 * i + 1]), Math.abs(v.z - ref[3 * i + 2]));
  }
  return worst;
}
