/**
 * Rotation conversions on flat typed arrays (docs/contracts.md conventions).
 *
 * - Matrix: 3x3 row-major, 9 numbers, column-vector convention (v' = R v).
 * - Quaternion: (w, x, y, z), unit; outputs have w >= 0.
 * - Axis-angle: rotation vector axis * angle, angle in [0, pi].
 * - 6D: first two ROWS of the matrix (PyTorch3D `matrix_to_rotation_6d`).
 * - Euler "ZYX": R = Rz(a) Ry(b) Rx(c), stored [a, b, c], b in [-pi/2, pi/2].
 *
 * Every function writes into `out` at `oo` and reads `src` at `so`; none allocates.
 * `out` may alias `src` only where noted.
 */

export type Vec = Float32Array | Float64Array | number[];

const SMALL = 1e-8;

/** Identity matrix into out[oo..oo+9). */
export function matIdentity(out: Vec, oo = 0): Vec {
  out[oo] = 1; out[oo + 1] = 0; out[oo + 2] = 0;
  out[oo + 3] = 0; out[oo + 4] = 1; out[oo + 5] = 0;
  out[oo + 6] = 0; out[oo + 7] = 0; out[oo + 8] = 1;
  return out;
}

/** out = A B (3x3). out may alias neither A nor B. */
export function matMul(a: Vec, ao: number, b: Vec, bo: number, out: Vec, oo = 0): Vec {
  for (let r = 0; r < 3; r++) {
    const a0 = a[ao + 3 * r], a1 = a[ao + 3 * r + 1], a2 = a[ao + 3 * r + 2];
    out[oo + 3 * r] = a0 * b[bo] + a1 * b[bo + 3] + a2 * b[bo + 6];
    out[oo + 3 * r + 1] = a0 * b[bo + 1] + a1 * b[bo + 4] + a2 * b[bo + 7];
    out[oo + 3 * r + 2] = a0 * b[bo + 2] + a1 * b[bo + 5] + a2 * b[bo + 8];
  }
  return out;
}

/** out = A^T B (3x3). out may alias neither A nor B. */
export function matMulTransA(a: Vec, ao: number, b: Vec, bo: number, out: Vec, oo = 0): Vec {
  for (let r = 0; r < 3; r++) {
    const a0 = a[ao + r], a1 = a[ao + 3 + r], a2 = a[ao + 6 + r];
    out[oo + 3 * r] = a0 * b[bo] + a1 * b[bo + 3] + a2 * b[bo + 6];
    out[oo + 3 * r + 1] = a0 * b[bo + 1] + a1 * b[bo + 4] + a2 * b[bo + 7];
    out[oo + 3 * r + 2] = a0 * b[bo + 2] + a1 * b[bo + 5] + a2 * b[bo + 8];
  }
  return out;
}

/** out = A^T. out may not alias A. */
export function matTranspose(a: Vec, ao: number, out: Vec, oo = 0): Vec {
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) out[oo + 3 * r + c] = a[ao + 3 * c + r];
  return out;
}

/** out = R v (3-vector). out may alias v. */
export function matVec(m: Vec, mo: number, v: Vec, vo: number, out: Vec, oo = 0): Vec {
  const x = v[vo], y = v[vo + 1], z = v[vo + 2];
  out[oo] = m[mo] * x + m[mo + 1] * y + m[mo + 2] * z;
  out[oo + 1] = m[mo + 3] * x + m[mo + 4] * y + m[mo + 5] * z;
  out[oo + 2] = m[mo + 6] * x + m[mo + 7] * y + m[mo + 8] * z;
  return out;
}

/** out = R^T v (3-vector). out may alias v. */
export function matTransVec(m: Vec, mo: number, v: Vec, vo: number, out: Vec, oo = 0): Vec {
  const x = v[vo], y = v[vo + 1], z = v[vo + 2];
  out[oo] = m[mo] * x + m[mo + 3] * y + m[mo + 6] * z;
  out[oo + 1] = m[mo + 1] * x + m[mo + 4] * y + m[mo + 7] * z;
  out[oo + 2] = m[mo + 2] * x + m[mo + 5] * y + m[mo + 8] * z;
  return out;
}

/** Rotation about x by angle (radians). */
export function rotX(angle: number, out: Vec, oo = 0): Vec {
  const c = Math.cos(angle), s = Math.sin(angle);
  out[oo] = 1; out[oo + 1] = 0; out[oo + 2] = 0;
  out[oo + 3] = 0; out[oo + 4] = c; out[oo + 5] = -s;
  out[oo + 6] = 0; out[oo + 7] = s; out[oo + 8] = c;
  return out;
}

/** Rotation about y by angle (radians). */
export function rotY(angle: number, out: Vec, oo = 0): Vec {
  const c = Math.cos(angle), s = Math.sin(angle);
  out[oo] = c; out[oo + 1] = 0; out[oo + 2] = s;
  out[oo + 3] = 0; out[oo + 4] = 1; out[oo + 5] = 0;
  out[oo + 6] = -s; out[oo + 7] = 0; out[oo + 8] = c;
  return out;
}

/** Rotation about z by angle (radians). */
export function rotZ(angle: number, out: Vec, oo = 0): Vec {
  const c = Math.cos(angle), s = Math.sin(angle);
  out[oo] = c; out[oo + 1] = -s; out[oo + 2] = 0;
  out[oo + 3] = s; out[oo + 4] = c; out[oo + 5] = 0;
  out[oo + 6] = 0; out[oo + 7] = 0; out[oo + 8] = 1;
  return out;
}

/** Axis-angle (rotation vector) -> matrix, Rodrigues with a Taylor expansion near 0. out may alias src. */
export function axisAngleToMatrix(src: Vec, so: number, out: Vec, oo = 0): Vec {
  const x = src[so], y = src[so + 1], z = src[so + 2];
  const t2 = x * x + y * y + z * z;
  let a: number, b: number; // R = I + a [v]x + b [v]x^2 with v the rotation vector
  if (t2 < 1e-10) {
    a = 1 - t2 / 6;
    b = 0.5 - t2 / 24;
  } else {
    const t = Math.sqrt(t2);
    a = Math.sin(t) / t;
    b = (1 - Math.cos(t)) / t2;
  }
  out[oo] = 1 - b * (y * y + z * z);
  out[oo + 1] = -a * z + b * x * y;
  out[oo + 2] = a * y + b * x * z;
  out[oo + 3] = a * z + b * x * y;
  out[oo + 4] = 1 - b * (x * x + z * z);
  out[oo + 5] = -a * x + b * y * z;
  out[oo + 6] = -a * y + b * x * z;
  out[oo + 7] = a * x + b * y * z;
  out[oo + 8] = 1 - b * (x * x + y * y);
  return out;
}

/** Axis-angle -> unit quaternion (w >= 0 for angles in [0, pi]). out may alias src. */
export function axisAngleToQuat(src: Vec, so: number, out: Vec, oo = 0): Vec {
  const x = src[so], y = src[so + 1], z = src[so + 2];
  const t2 = x * x + y * y + z * z;
  const t = Math.sqrt(t2);
  const h = 0.5 * t;
  // sin(t/2)/t, Taylor near 0
  const k = t < 1e-4 ? 0.5 - t2 / 48 : Math.sin(h) / t;
  let w = Math.cos(h), qx = x * k, qy = y * k, qz = z * k;
  if (w < 0) { w = -w; qx = -qx; qy = -qy; qz = -qz; }
  out[oo] = w; out[oo + 1] = qx; out[oo + 2] = qy; out[oo + 3] = qz;
  return out;
}

/** Quaternion (any norm > 0) -> axis-angle with angle in [0, pi]. out may alias src. */
export function quatToAxisAngle(src: Vec, so: number, out: Vec, oo = 0): Vec {
  let w = src[so], x = src[so + 1], y = src[so + 2], z = src[so + 3];
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  const s = Math.sqrt(x * x + y * y + z * z);
  const angle = 2 * Math.atan2(s, w);
  // angle / sin(angle/2) scaled by the quaternion norm; near 0 use angle/s ~ 2/w
  const k = s < 1e-8 ? 2 / w : angle / s;
  out[oo] = x * k; out[oo + 1] = y * k; out[oo + 2] = z * k;
  return out;
}

/** Quaternion (w,x,y,z), normalised internally -> matrix. out may alias src only if offsets do not overlap. */
export function quatToMatrix(src: Vec, so: number, out: Vec, oo = 0): Vec {
  let w = src[so], x = src[so + 1], y = src[so + 2], z = src[so + 3];
  const n = Math.sqrt(w * w + x * x + y * y + z * z);
  if (!(n > SMALL)) throw new Error(`rotations.quatToMatrix: quaternion norm ${n} is not positive`);
  w /= n; x /= n; y /= n; z /= n;
  out[oo] = 1 - 2 * (y * y + z * z);
  out[oo + 1] = 2 * (x * y - w * z);
  out[oo + 2] = 2 * (x * z + w * y);
  out[oo + 3] = 2 * (x * y + w * z);
  out[oo + 4] = 1 - 2 * (x * x + z * z);
  out[oo + 5] = 2 * (y * z - w * x);
  out[oo + 6] = 2 * (x * z - w * y);
  out[oo + 7] = 2 * (y * z + w * x);
  out[oo + 8] = 1 - 2 * (x * x + y * y);
  return out;
}

/** Rotation matrix -> unit quaternion (Shepperd's method, robust at every angle), w >= 0. */
export function matrixToQuat(m: Vec, mo: number, out: Vec, oo = 0): Vec {
  const m00 = m[mo], m01 = m[mo + 1], m02 = m[mo + 2];
  const m10 = m[mo + 3], m11 = m[mo + 4], m12 = m[mo + 5];
  const m20 = m[mo + 6], m21 = m[mo + 7], m22 = m[mo + 8];
  const tr = m00 + m11 + m22;
  let w: number, x: number, y: number, z: number;
  if (tr >= m00 && tr >= m11 && tr >= m22) {
    const s = 2 * Math.sqrt(Math.max(1 + tr, 0));
    w = 0.25 * s; x = (m21 - m12) / s; y = (m02 - m20) / s; z = (m10 - m01) / s;
  } else if (m00 >= m11 && m00 >= m22) {
    const s = 2 * Math.sqrt(Math.max(1 + m00 - m11 - m22, 0));
    w = (m21 - m12) / s; x = 0.25 * s; y = (m01 + m10) / s; z = (m02 + m20) / s;
  } else if (m11 >= m22) {
    const s = 2 * Math.sqrt(Math.max(1 + m11 - m00 - m22, 0));
    w = (m02 - m20) / s; x = (m01 + m10) / s; y = 0.25 * s; z = (m12 + m21) / s;
  } else {
    const s = 2 * Math.sqrt(Math.max(1 + m22 - m00 - m11, 0));
    w = (m10 - m01) / s; x = (m02 + m20) / s; y = (m12 + m21) / s; z = 0.25 * s;
  }
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  const n = Math.sqrt(w * w + x * x + y * y + z * z);
  out[oo] = w / n; out[oo + 1] = x / n; out[oo + 2] = y / n; out[oo + 3] = z / n;
  return out;
}

/** Matrix -> 6D: the first two rows. */
export function matrixTo6d(m: Vec, mo: number, out: Vec, oo = 0): Vec {
  for (let i = 0; i < 6; i++) out[oo + i] = m[mo + i];
  return out;
}

/**
 * 6D -> matrix by Gram-Schmidt (PyTorch3D `rotation_6d_to_matrix`):
 * b1 = normalize(a1); b2 = normalize(a2 - (b1.a2) b1); b3 = b1 x b2; rows b1, b2, b3.
 * Throws if a1 is zero or a2 is parallel to a1 (no rotation is defined).
 */
export function rot6dToMatrix(src: Vec, so: number, out: Vec, oo = 0): Vec {
  const a1x = src[so], a1y = src[so + 1], a1z = src[so + 2];
  const a2x = src[so + 3], a2y = src[so + 4], a2z = src[so + 5];
  const n1 = Math.sqrt(a1x * a1x + a1y * a1y + a1z * a1z);
  if (!(n1 > 1e-12)) throw new Error(`rotations.rot6dToMatrix: first 6D row has norm ${n1} at offset ${so}`);
  const b1x = a1x / n1, b1y = a1y / n1, b1z = a1z / n1;
  const d = b1x * a2x + b1y * a2y + b1z * a2z;
  let ux = a2x - d * b1x, uy = a2y - d * b1y, uz = a2z - d * b1z;
  const n2 = Math.sqrt(ux * ux + uy * uy + uz * uz);
  if (!(n2 > 1e-12)) throw new Error(`rotations.rot6dToMatrix: 6D rows are parallel (residual ${n2}) at offset ${so}`);
  ux /= n2; uy /= n2; uz /= n2;
  out[oo] = b1x; out[oo + 1] = b1y; out[oo + 2] = b1z;
  out[oo + 3] = ux; out[oo + 4] = uy; out[oo + 5] = uz;
  out[oo + 6] = b1y * uz - b1z * uy;
  out[oo + 7] = b1z * ux - b1x * uz;
  out[oo + 8] = b1x * uy - b1y * ux;
  return out;
}

/**
 * Matrix -> ZYX Euler [a, b, c] with R = Rz(a) Ry(b) Rx(c), b in [-pi/2, pi/2].
 * At gimbal lock (|cos b| ~ 0) c is set to 0 and a absorbs the remaining rotation.
 */
export function matrixToEulerZYX(m: Vec, mo: number, out: Vec, oo = 0): Vec {
  const r00 = m[mo], r10 = m[mo + 3], r20 = m[mo + 6];
  const cb = Math.sqrt(r00 * r00 + r10 * r10);
  const b = Math.atan2(-r20, cb);
  let a: number, c: number;
  if (cb > 1e-7) {
    a = Math.atan2(r10, r00);
    c = Math.atan2(m[mo + 7], m[mo + 8]);
  } else {
    a = Math.atan2(-m[mo + 1], m[mo + 4]);
    c = 0;
  }
  out[oo] = a; out[oo + 1] = b; out[oo + 2] = c;
  return out;
}

/** ZYX Euler [a, b, c] -> R = Rz(a) Ry(b) Rx(c). out may alias src only if offsets do not overlap. */
export function eulerZYXToMatrix(src: Vec, so: number, out: Vec, oo = 0): Vec {
  const ca = Math.cos(src[so]), sa = Math.sin(src[so]);
  const cb = Math.cos(src[so + 1]), sb = Math.sin(src[so + 1]);
  const cc = Math.cos(src[so + 2]), sc = Math.sin(src[so + 2]);
  out[oo] = ca * cb;
  out[oo + 1] = ca * sb * sc - sa * cc;
  out[oo + 2] = ca * sb * cc + sa * sc;
  out[oo + 3] = sa * cb;
  out[oo + 4] = sa * sb * sc + ca * cc;
  out[oo + 5] = sa * sb * cc - ca * sc;
  out[oo + 6] = -sb;
  out[oo + 7] = cb * sc;
  out[oo + 8] = cb * cc;
  return out;
}

/** Yaw a of the ZYX decomposition (rotation about world z), robust at gimbal lock. */
export function yawZYX(m: Vec, mo: number): number {
  const r00 = m[mo], r10 = m[mo + 3];
  if (Math.sqrt(r00 * r00 + r10 * r10) > 1e-7) return Math.atan2(r10, r00);
  return Math.atan2(-m[mo + 1], m[mo + 4]);
}

/**
 * Spherical linear interpolation of unit quaternions q0 -> q1 at t in [0, 1], shortest arc.
 * out may alias q0 or q1.
 */
export function quatSlerp(q0: Vec, o0: number, q1: Vec, o1: number, t: number, out: Vec, oo = 0): Vec {
  const aw = q0[o0], ax = q0[o0 + 1], ay = q0[o0 + 2], az = q0[o0 + 3];
  let bw = q1[o1], bx = q1[o1 + 1], by = q1[o1 + 2], bz = q1[o1 + 3];
  let cos = aw * bw + ax * bx + ay * by + az * bz;
  if (cos < 0) { cos = -cos; bw = -bw; bx = -bx; by = -by; bz = -bz; }
  let k0: number, k1: number;
  if (cos > 0.9995) {
    k0 = 1 - t; k1 = t;
  } else {
    const th = Math.acos(Math.min(cos, 1));
    const s = Math.sin(th);
    k0 = Math.sin((1 - t) * th) / s;
    k1 = Math.sin(t * th) / s;
  }
  let w = k0 * aw + k1 * bw, x = k0 * ax + k1 * bx, y = k0 * ay + k1 * by, z = k0 * az + k1 * bz;
  const n = Math.sqrt(w * w + x * x + y * y + z * z);
  w /= n; x /= n; y /= n; z /= n;
  if (w < 0) { w = -w; x = -x; y = -y; z = -z; }
  out[oo] = w; out[oo + 1] = x; out[oo + 2] = y; out[oo + 3] = z;
  return out;
}

/** A conversion reading `src` at `so` and writing `out` at `oo` (the shape of every function here). */
export type Conversion = (src: Vec, so: number, out: Vec, oo?: number) => Vec;

/** `first` then `second`, through a scratch buffer of `size` numbers owned by the composite. */
function composed(first: Conversion, second: Conversion, size: number): Conversion {
  const tmp = new Float64Array(size);
  return (src, so, out, oo = 0) => second(first(src, so, tmp, 0), 0, out, oo);
}

/** Rotation matrix -> axis-angle (via the quaternion; robust near 0 and pi). */
export const matrixToAxisAngle: Conversion = composed(matrixToQuat, quatToAxisAngle, 4);

/** Axis-angle -> 6D. */
export const axisAngleTo6d: Conversion = composed(axisAngleToMatrix, matrixTo6d, 9);

/** 6D -> axis-angle. */
export const rot6dToAxisAngle: Conversion = composed(rot6dToMatrix, matrixToAxisAngle, 9);
