/**
 * Analytic two-bone IK of one SMPL-H leg (hip 1/2 - knee 4/5 - ankle 7/8) with a knee pole.
 *
 * Given the frame's world rotations and positions (kinematics.forwardKinematics) and an ankle target:
 * - the hip-to-target distance d is clamped to [|l1 - l2|, l1 + l2] (less IK_REACH_MARGIN);
 * - the bend plane holds the hip-target line and the pole: the current knee's offset from that line
 *   plus POLE_FORWARD (1 cm) of the pelvis' forward axis (+Z of the body frame), which decides only
 *   when the leg is straight (knees bend forward);
 * - new knee k' = a + l1 (cos(alpha) u + sin(alpha) p), cos(alpha) = (l1^2 + d^2 - l2^2) / (2 l1 d);
 * - the thigh turns by the shortest arc from its current direction to k' - a, the shin by the
 *   shortest arc from its turned direction to target - k'; the ankle keeps its world rotation, so the
 *   foot (and the toes, which follow the ankle) keeps its orientation on the ground.
 * New local rotations are written as 6D (first two rows) into the frame's hip, knee and ankle slots.
 * No allocation.
 */
import { PARENTS } from '../skeleton';
import { matMul, matMulTransA, type Vec } from '../rotations';

export const POLE_FORWARD = 0.01;
export const IK_REACH_MARGIN = 1e-4;

const R1 = new Float64Array(9), R2 = new Float64Array(9), Gh = new Float64Array(9), Gk = new Float64Array(9);
const tmp = new Float64Array(9), R21 = new Float64Array(9), shin = new Float64Array(3);

/** R = the shortest-arc rotation taking unit u to unit v (R = I + K + K^2 / (1 + c)). */
function arc(ux: number, uy: number, uz: number, vx: number, vy: number, vz: number, R: Float64Array): void {
  const kx = uy * vz - uz * vy, ky = uz * vx - ux * vz, kz = ux * vy - uy * vx;
  const c = ux * vx + uy * vy + uz * vz;
  const f = c > -1 + 1e-12 ? 1 / (1 + c) : 0;
  R[0] = 1 - f * (ky * ky + kz * kz); R[1] = -kz + f * kx * ky; R[2] = ky + f * kx * kz;
  R[3] = kz + f * kx * ky; R[4] = 1 - f * (kx * kx + kz * kz); R[5] = -kx + f * ky * kz;
  R[6] = -ky + f * kx * kz; R[7] = kx + f * ky * kz; R[8] = 1 - f * (kx * kx + ky * ky);
}

/** The local rotation of a child (world B) under its parent (world A), A^T B, as 6D into f[o..o+6). */
function writeLocal6d(a: Float64Array, ao: number, b: Float64Array, bo: number, f: Vec, o: number): void {
  matMulTransA(a, ao, b, bo, tmp, 0);
  for (let i = 0; i < 6; i++) f[o + i] = tmp[i];
}

/**
 * Moves the ankle of leg `side` (0 left, 1 right) of the frame at f[o..] to (tx, ty, tz).
 * G, P: world rotations / positions from forwardKinematics of that frame (G and P are not
 * updated). Returns the distance left between the reached ankle and the target (0 when reachable).
 */
export function solveLegIK(f: Vec, o: number, side: 0 | 1, G: Float64Array, P: Float64Array, tx: number, ty: number, tz: number): number {
  const hip = 1 + side, knee = 4 + side, ankle = 7 + side;
  const ha = 3 * hip, ka = 3 * knee, aa = 3 * ankle;
  const ax = P[ha], ay = P[ha + 1], az = P[ha + 2];
  const bx = P[ka] - ax, by = P[ka + 1] - ay, bz = P[ka + 2] - az; // thigh
  const cx = P[aa] - P[ka], cy = P[aa + 1] - P[ka + 1], cz = P[aa + 2] - P[ka + 2]; // shin
  const l1 = Math.hypot(bx, by, bz), l2 = Math.hypot(cx, cy, cz);
  let dx = tx - ax, dy = ty - ay, dz = tz - az;
  const d0 = Math.hypot(dx, dy, dz);
  if (!(l1 > 1e-6 && l2 > 1e-6 && d0 > 1e-6)) return d0;
  const ux = dx / d0, uy = dy / d0, uz = dz / d0;
  const d = Math.min(l1 + l2 - IK_REACH_MARGIN, Math.max(Math.abs(l1 - l2) + IK_REACH_MARGIN, d0));
  // pole: the knee's offset from the hip-target line, plus a little of the pelvis' forward axis
  const bu = bx * ux + by * uy + bz * uz;
  const fx = G[2], fy = G[5], fz = G[8]; // pelvis world rotation times (0, 0, 1)
  const fu = fx * ux + fy * uy + fz * uz;
  let px = bx - bu * ux + POLE_FORWARD * (fx - fu * ux);
  let py = by - bu * uy + POLE_FORWARD * (fy - fu * uy);
  let pz = bz - bu * uz + POLE_FORWARD * (fz - fu * uz);
  let pn = Math.hypot(px, py, pz);
  if (!(pn > 1e-9)) { // target straight along the pelvis' forward axis: any perpendicular will do
    px = uy; py = -ux; pz = 0; pn = Math.hypot(px, py, pz);
    if (!(pn > 1e-9)) { px = 1; py = 0; pz = 0; pn = 1; }
  }
  px /= pn; py /= pn; pz /= pn;
  const cosA = Math.min(1, Math.max(-1, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)));
  const sinA = Math.sqrt(Math.max(0, 1 - cosA * cosA));
  // new thigh direction and new knee (relative to the hip)
  const nbx = cosA * ux + sinA * px, nby = cosA * uy + sinA * py, nbz = cosA * uz + sinA * pz;
  arc(bx / l1, by / l1, bz / l1, nbx, nby, nbz, R1);
  // the shin turned with the thigh, then onto (reached ankle - new knee)
  shin[0] = R1[0] * cx + R1[1] * cy + R1[2] * cz;
  shin[1] = R1[3] * cx + R1[4] * cy + R1[5] * cz;
  shin[2] = R1[6] * cx + R1[7] * cy + R1[8] * cz;
  const ex = d * ux - l1 * nbx, ey = d * uy - l1 * nby, ez = d * uz - l1 * nbz;
  const en = Math.hypot(ex, ey, ez);
  arc(shin[0] / l2, shin[1] / l2, shin[2] / l2, ex / en, ey / en, ez / en, R2);
  matMul(R1, 0, G, 9 * hip, Gh); // new hip world rotation
  matMul(R2, 0, R1, 0, R21);
  matMul(R21, 0, G, 9 * knee, Gk); // new knee world rotation
  writeLocal6d(G, 9 * PARENTS[hip], Gh, 0, f, o + 6 * hip);
  writeLocal6d(Gh, 0, Gk, 0, f, o + 6 * knee);
  writeLocal6d(Gk, 0, G, 9 * ankle, f, o + 6 * ankle); // the ankle keeps its world rotation
  return Math.abs(d0 - d);
}
