/**
 * A reference skeleton in the SMPL-H layout (52 joints, DESIGN §2), built from published
 * anthropometric proportions, never from the licensed model: Drillis & Contini (1966) segment
 * lengths as fractions of standing height H, as tabulated in D. A. Winter, "Biomechanics and Motor
 * Control of Human Movement", fig. 4.1 (hip 0.530 H, knee 0.285 H, ankle 0.039 H, shoulder 0.818 H,
 * chin 0.870 H; upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, foot 0.152 H). The shoulder joint
 * centres sit 0.2 H apart (inside the 0.259 H shoulder breadth), which puts the arm span near 1.05 H. Joint centres between the landmarks (pelvis, spine, neck, collars, hip centres,
 * fingers) are placed by plain anatomy.
 *
 * Body frame as SMPL-H: Y up, faces +Z, left = +x, T-pose, metres. The origin sits 0.6 H above the
 * floor (SMPL-H's own origin is not at the pelvis either), so the rest pelvis J_0 is not zero.
 * It stands in for a user's SMPL-H body where none is loaded: NPZ export writes AMASS `trans` for
 * its J_0 (pelvis = J_0 + trans) and maps the poses onto its rest frames.
 */
import { JOINT_NAMES, NUM_JOINTS } from './skeleton';

export const REFERENCE_HEIGHT = 1.7;
const ORIGIN_ABOVE_FLOOR = 0.6;

/** (x, height above floor, z) of each centre / left joint, in units of H; the right side mirrors x. */
const LEFT_AND_CENTRE: Record<string, [number, number, number]> = {
  pelvis: [0, 0.565, -0.004],
  left_hip: [0.052, 0.53, 0],
  spine1: [0, 0.62, -0.012],
  left_knee: [0.055, 0.285, 0.004],
  spine2: [0, 0.68, -0.008],
  left_ankle: [0.057, 0.039, -0.012],
  spine3: [0, 0.72, 0.002],
  left_foot: [0.062, 0.012, 0.064],
  neck: [0, 0.83, -0.008],
  left_collar: [0.02, 0.8, 0.004],
  head: [0, 0.87, 0.006],
  left_shoulder: [0.1, 0.818, -0.004],
  left_elbow: [0.286, 0.818, -0.008],
  left_wrist: [0.432, 0.818, -0.004],
};
const FINGER_Z: Record<string, number> = { index: 0.012, middle: 0.004, ring: -0.004, pinky: -0.012 };
// segment lengths (units of H) MCP -> PIP -> DIP, from the wrist to the knuckle: 0.5 hand length
const FINGER_SEG = [0.054, 0.024, 0.016];
const THUMB: [number, number, number][] = [[0.014, -0.006, 0.014], [0.032, -0.008, 0.026], [0.048, -0.01, 0.034]];

/** The reference rest joints (52 * 3) for standing height `height` (metres). */
export function referenceSkeleton(height = REFERENCE_HEIGHT): Float32Array {
  if (!(Number.isFinite(height) && height > 0.5 && height < 2.5)) throw new Error(`smplhReference: height ${height} m is not a human height`);
  const out = new Float32Array(3 * NUM_JOINTS);
  const put = (name: string, v: [number, number, number]) => {
    const set = (n: string, sx: number) => {
      const j = JOINT_NAMES.indexOf(n);
      if (j < 0) throw new Error(`smplhReference: no joint "${n}"`);
      out[3 * j] = sx * v[0] * height;
      out[3 * j + 1] = (v[1] - ORIGIN_ABOVE_FLOOR) * height;
      out[3 * j + 2] = v[2] * height;
    };
    set(name, 1);
    if (name.startsWith('left_')) set(`right_${name.slice(5)}`, -1);
  };
  for (const [n, v] of Object.entries(LEFT_AND_CENTRE)) put(n, v);
  const w = LEFT_AND_CENTRE.left_wrist;
  for (const [f, z] of Object.entries(FINGER_Z)) {
    let x = w[0];
    for (let k = 0; k < 3; k++) {
      x += FINGER_SEG[k] * (f === 'pinky' ? 0.8 : f === 'middle' ? 1.05 : 1);
      put(`left_${f}${k + 1}`, [x, w[1], w[2] + z]);
    }
  }
  THUMB.forEach((d, k) => put(`left_thumb${k + 1}`, [w[0] + d[0], w[1] + d[1], w[2] + d[2]]));
  return out;
}

/** Height of the floor (soles) in the reference body frame, metres. */
export function referenceFloorY(height = REFERENCE_HEIGHT): number {
  return -ORIGIN_ABOVE_FLOOR * height;
}
