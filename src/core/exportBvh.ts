/**
 * BVH export of a motion on the SMPL-H skeleton (52 joints, names from DESIGN §2).
 *
 * - Y up (the usual BVH convention, what Blender's and most engines' importers expect): the Z-up
 *   world is turned by Rx(-90 deg), the same fixed rotation the viewer uses.
 * - Units: centimetres (offsets and root positions x100; most BVH tools and MotionBuilder) or metres
 *   (Blender's importer, whose scale defaults to 1.0).
 * - Root: Xposition Yposition Zposition Zrotation Yrotation Xrotation, offset 0 (the position
 *   channels hold the pelvis world position). Other joints: Zrotation Yrotation Xrotation, i.e.
 *   R = Rz(a) Ry(b) Rx(c) in degrees, the local rotation relative to the T-pose rest.
 * - Leaf joints get an End Site continuing their parent bone (3 cm).

 */
import { FRAME_DIM, TRANS_OFFSET } from './frame';
import { matMul, matrixToEulerZYX, rot6dToMatrix } from './rotations';

export interface BvhSkeleton {
  jointNames: readonly string[];
  parents: ArrayLike<number>;
  /** Rest joint positions in the body frame (metres), 3 per joint. */
  restJoints: ArrayLike<number>;
}

export type BvhUnits = 'cm' | 'm';
const RAD2DEG = 180 / Math.PI;
/** Rx(-90 deg): Z-up world -> Y-up. */
const TO_Y_UP = [1, 0, 0, 0, 0, 1, 0, -1, 0];

function fmt(v: number): string {
  const r = Math.round(v * 1e5) / 1e5;
  return Object.is(r, -0) ? '0' : String(r);
}

/** Writes BVH text for `frames` (N x 315) at `fps` in `units`. Throws on inconsistent input. */
export function exportBvh(skel: BvhSkeleton, frames: Float32Array, fps: number, units: BvhUnits = 'cm'): string {
  if (units !== 'cm' && units !== 'm') throw new Error(`exportBvh: units "${units}" must be "cm" or "m"`);
  const CM = units === 'cm' ? 100 : 1;
  const n = skel.jointNames.length;
  if (skel.parents.length !== n || skel.restJoints.length !== 3 * n) {
    throw new Error(`exportBvh: ${n} joint names, ${skel.parents.length} parents, ${skel.restJoints.length / 3} rest joints disagree`);
  }
  if (n * 6 + 3 > FRAME_DIM) throw new Error(`exportBvh: ${n} joints do not fit a ${FRAME_DIM}-d frame`);
  if (frames.length % FRAME_DIM !== 0) throw new Error(`exportBvh: frames length ${frames.length} is not a multiple of ${FRAME_DIM}`);
  if (!(fps > 0)) throw new Error(`exportBvh: fps ${fps} must be positive`);
  const names = skel.jointNames.map((s, j) => (/^[A-Za-z0-9_.-]+$/.test(s) ? s : `joint${j}`));
  const children: number[][] = Array.from({ length: n }, () => []);
  for (let j = 1; j < n; j++) {
    const p = skel.parents[j];
    if (!(p >= 0 && p < j)) throw new Error(`exportBvh: parent ${p} of joint ${j} must come before it`);
    children[p].push(j);
  }
  const J = skel.restJoints;
  const lines: string[] = ['HIERARCHY'];
  const order: number[] = [];
  const write = (j: number, depth: number) => {
    const ind = '  '.repeat(depth);
    order.push(j);
    if (j === 0) {
      lines.push(`ROOT ${names[0]}`, '{', `${ind}  OFFSET 0 0 0`,
        `${ind}  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation`);
    } else {
      const p = skel.parents[j];
      lines.push(`${ind}JOINT ${names[j]}`, `${ind}{`,
        `${ind}  OFFSET ${fmt((J[3 * j] - J[3 * p]) * CM)} ${fmt((J[3 * j + 1] - J[3 * p + 1]) * CM)} ${fmt((J[3 * j + 2] - J[3 * p + 2]) * CM)}`,
        `${ind}  CHANNELS 3 Zrotation Yrotation Xrotation`);
    }
    if (children[j].length === 0) {
      const p = j === 0 ? -1 : skel.parents[j];
      let dx = 0, dy = 0.03 * CM, dz = 0;
      if (p >= 0) {
        const vx = J[3 * j] - J[3 * p], vy = J[3 * j + 1] - J[3 * p + 1], vz = J[3 * j + 2] - J[3 * p + 2];
        const len = Math.hypot(vx, vy, vz) || 1;
        dx = (vx / len) * 0.03 * CM; dy = (vy / len) * 0.03 * CM; dz = (vz / len) * 0.03 * CM;
      }
      lines.push(`${ind}  End Site`, `${ind}  {`, `${ind}    OFFSET ${fmt(dx)} ${fmt(dy)} ${fmt(dz)}`, `${ind}  }`);
    }
    for (const c of children[j]) write(c, depth + 1);
    lines.push(`${ind}}`);
  };
  write(0, 0);
  const T = frames.length / FRAME_DIM;
  lines.push('MOTION', `Frames: ${T}`, `Frame Time: ${fmt(1 / fps)}`);
  const R = new Float64Array(9), R2 = new Float64Array(9), e = new Float64Array(3), pos = new Float64Array(3);
  for (let t = 0; t < T; t++) {
    const o = t * FRAME_DIM;
    const vals: string[] = [];
    const tx = J[0] + frames[o + TRANS_OFFSET], ty = J[1] + frames[o + TRANS_OFFSET + 1], tz = J[2] + frames[o + TRANS_OFFSET + 2];
    pos[0] = tx; pos[1] = tz; pos[2] = -ty; // TO_Y_UP applied to the pelvis position
    vals.push(fmt(pos[0] * CM), fmt(pos[1] * CM), fmt(pos[2] * CM));
    for (const j of order) {
      rot6dToMatrix(frames, o + 6 * j, R, 0);
      let M: Float64Array = R;
      if (j === 0) { matMul(TO_Y_UP, 0, R, 0, R2, 0); M = R2; }
      matrixToEulerZYX(M, 0, e, 0);
      vals.push(fmt(e[0] * RAD2DEG), fmt(e[1] * RAD2DEG), fmt(e[2] * RAD2DEG));
    }
    lines.push(vals.join(' '));
  }
  return `${lines.join('\n')}\n`;
}
