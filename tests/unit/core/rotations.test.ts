import { describe, expect, it } from 'vitest';
import fc from 'fast-check';
import {
  axisAngleToMatrix, axisAngleToQuat, eulerZYXToMatrix, matMul, matrixTo6d, matrixToAxisAngle,
  matrixToEulerZYX, matrixToQuat, quatSlerp, quatToAxisAngle, quatToMatrix, rot6dToMatrix,
  rotX, rotY, rotZ, matTranspose, yawZYX,
} from '../../../src/core/rotations';

const f64 = (n: number) => new Float64Array(n);
function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}
/** Rotation vector with a given angle and a random axis. */
const axisAngleArb = (minAngle = 0, maxAngle = Math.PI) =>
  fc.tuple(
    fc.double({ min: -1, max: 1, noNaN: true }), fc.double({ min: -1, max: 1, noNaN: true }),
    fc.double({ min: -1, max: 1, noNaN: true }), fc.double({ min: minAngle, max: maxAngle, noNaN: true }),
  ).filter(([x, y, z]) => x * x + y * y + z * z > 1e-4).map(([x, y, z, t]) => {
    const n = Math.hypot(x, y, z);
    return [x / n * t, y / n * t, z / n * t];
  });

function isRotation(m: ArrayLike<number>): boolean {
  const mt = matTranspose(m as Float64Array, 0, f64(9));
  const p = matMul(m as Float64Array, 0, mt, 0, f64(9));
  const det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
  return maxDiff(p, [1, 0, 0, 0, 1, 0, 0, 0, 1]) < 1e-9 && Math.abs(det - 1) < 1e-9;
}

describe('rotations', () => {
  it('Rx/Ry/Rz rotate the basis the right-handed way', () => {
    const m = f64(9);
    rotZ(Math.PI / 2, m);
    // Rz(90) maps x to y: first column is (0,1,0)
    expect(maxDiff([m[0], m[3], m[6]], [0, 1, 0])).toBeLessThan(1e-12);
    rotX(Math.PI / 2, m);
    expect(maxDiff([m[1], m[4], m[7]], [0, 0, 1])).toBeLessThan(1e-12); // y -> z
    rotY(Math.PI / 2, m);
    expect(maxDiff([m[2], m[5], m[8]], [1, 0, 0])).toBeLessThan(1e-12); // z -> x
  });

  it('axis-angle -> matrix matches Rz for a z rotation vector', () => {
    const m = axisAngleToMatrix([0, 0, 0.7], 0, f64(9));
    expect(maxDiff(m, rotZ(0.7, f64(9)))).toBeLessThan(1e-12);
  });

  it('axis-angle <-> matrix round trip, including near 0 and near pi', () => {
    fc.assert(fc.property(fc.oneof(axisAngleArb(0, 1e-6), axisAngleArb(0, Math.PI - 1e-3), axisAngleArb(Math.PI - 1e-3, Math.PI - 1e-7)), (aa) => {
      const m = axisAngleToMatrix(aa, 0, f64(9));
      expect(isRotation(m)).toBe(true);
      const back = matrixToAxisAngle(m, 0, f64(3));
      // near pi, v and -v are the same rotation: compare matrices, and vectors where unambiguous
      expect(maxDiff(axisAngleToMatrix(back, 0, f64(9)), m)).toBeLessThan(1e-9);
      if (Math.hypot(aa[0], aa[1], aa[2]) < Math.PI - 1e-3) expect(maxDiff(back, aa)).toBeLessThan(1e-7);
    }), { numRuns: 500 });
  });

  it('quaternion <-> matrix and quaternion <-> axis-angle round trips; w >= 0', () => {
    fc.assert(fc.property(axisAngleArb(), (aa) => {
      const q = axisAngleToQuat(aa, 0, f64(4));
      expect(q[0]).toBeGreaterThanOrEqual(0);
      expect(Math.abs(Math.hypot(q[0], q[1], q[2], q[3]) - 1)).toBeLessThan(1e-12);
      const m = quatToMatrix(q, 0, f64(9));
      expect(maxDiff(m, axisAngleToMatrix(aa, 0, f64(9)))).toBeLessThan(1e-9);
      const q2 = matrixToQuat(m, 0, f64(4));
      const s = q2[0] * q[0] + q2[1] * q[1] + q2[2] * q[2] + q2[3] * q[3] < 0 ? -1 : 1;
      expect(maxDiff(q2.map((v) => v * s), q)).toBeLessThan(1e-9);
      expect(maxDiff(axisAngleToMatrix(quatToAxisAngle(q, 0, f64(3)), 0, f64(9)), m)).toBeLessThan(1e-9);
    }), { numRuns: 500 });
  });

  it('6D round trip and Gram-Schmidt of an unnormalised 6D', () => {
    fc.assert(fc.property(axisAngleArb(), fc.double({ min: 0.1, max: 10, noNaN: true }), fc.double({ min: -3, max: 3, noNaN: true }), (aa, scale, shear) => {
      const m = axisAngleToMatrix(aa, 0, f64(9));
      const six = matrixTo6d(m, 0, f64(6));
      expect(maxDiff(rot6dToMatrix(six, 0, f64(9)), m)).toBeLessThan(1e-12);
      // a1 scaled, a2 sheared along a1: same rotation after Gram-Schmidt
      const raw = [six[0] * scale, six[1] * scale, six[2] * scale,
        (six[3] + shear * six[0]) * 2, (six[4] + shear * six[1]) * 2, (six[5] + shear * six[2]) * 2];
      expect(maxDiff(rot6dToMatrix(raw, 0, f64(9)), m)).toBeLessThan(1e-9);
    }), { numRuns: 300 });
  });

  it('6D -> matrix rejects degenerate input with the module name', () => {
    expect(() => rot6dToMatrix([0, 0, 0, 0, 1, 0], 0, f64(9))).toThrow(/rotations\.rot6dToMatrix/);
    expect(() => rot6dToMatrix([1, 0, 0, 2, 0, 0], 0, f64(9))).toThrow(/parallel/);
  });

  it('ZYX Euler: R = Rz(a) Ry(b) Rx(c) and round trip', () => {
    fc.assert(fc.property(
      fc.double({ min: -Math.PI + 1e-6, max: Math.PI - 1e-6, noNaN: true }),
      fc.double({ min: -Math.PI / 2 + 1e-3, max: Math.PI / 2 - 1e-3, noNaN: true }),
      fc.double({ min: -Math.PI + 1e-6, max: Math.PI - 1e-6, noNaN: true }),
      (a, b, c) => {
        const m = eulerZYXToMatrix([a, b, c], 0, f64(9));
        const ref = matMul(matMul(rotZ(a, f64(9)), 0, rotY(b, f64(9)), 0, f64(9)), 0, rotX(c, f64(9)), 0, f64(9));
        expect(maxDiff(m, ref)).toBeLessThan(1e-12);
        const e = matrixToEulerZYX(m, 0, f64(3));
        expect(maxDiff(e, [a, b, c])).toBeLessThan(1e-7);
        expect(yawZYX(m, 0)).toBeCloseTo(a, 7);
      }), { numRuns: 500 });
  });

  it('ZYX Euler at gimbal lock still reproduces the matrix', () => {
    for (const b of [Math.PI / 2, -Math.PI / 2]) {
      const m = eulerZYXToMatrix([0.3, b, -0.4], 0, f64(9));
      const e = matrixToEulerZYX(m, 0, f64(3));
      expect(Math.abs(e[1] - b)).toBeLessThan(1e-6);
      expect(maxDiff(eulerZYXToMatrix(e, 0, f64(9)), m)).toBeLessThan(1e-6);
    }
  });

  it('slerp: endpoints, midpoint halves the angle, shortest arc', () => {
    const q0 = axisAngleToQuat([0, 0, 0], 0, f64(4));
    const q1 = axisAngleToQuat([0, 0, 2], 0, f64(4));
    expect(maxDiff(quatSlerp(q0, 0, q1, 0, 0, f64(4)), q0)).toBeLessThan(1e-12);
    expect(maxDiff(quatSlerp(q0, 0, q1, 0, 1, f64(4)), q1)).toBeLessThan(1e-12);
    const mid = quatToAxisAngle(quatSlerp(q0, 0, q1, 0, 0.5, f64(4)), 0, f64(3));
    expect(maxDiff(mid, [0, 0, 1])).toBeLessThan(1e-12);
    const neg = q1.map((v) => -v);
    expect(maxDiff(quatToAxisAngle(quatSlerp(q0, 0, neg, 0, 0.5, f64(4)), 0, f64(3)), [0, 0, 1])).toBeLessThan(1e-12);
  });
});
