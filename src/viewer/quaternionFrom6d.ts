import { Matrix4, Quaternion } from 'three';
import { rot6dToMatrix, type Vec } from '../core/rotations';

/**
 * 6D rotation (PyTorch3D layout, docs/contracts.md) at src[offset..offset+6) -> three.js quaternion,
 * via the core Gram-Schmidt. No allocation: module scratch. Degenerate 6D throws in the core; frames are
 * validated when they enter the player (validateFrames), so the render loop never meets one.
 */
const m9 = new Float64Array(9);
const m4 = new Matrix4();

export function quaternionFrom6d(src: Vec, offset: number, out: Quaternion): Quaternion {
  rot6dToMatrix(src, offset, m9, 0);
  // Matrix4.set takes row-major arguments; m9 is row-major.
  m4.set(m9[0], m9[1], m9[2], 0, m9[3], m9[4], m9[5], 0, m9[6], m9[7], m9[8], 0, 0, 0, 0, 1);
  return out.setFromRotationMatrix(m4);
}
