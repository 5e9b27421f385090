"""The numerical pieces of motion finishing, numpy float64, line for line the TypeScript ones
(src/core/rotations.ts, src/core/finish/{inertialize,contacts,twoBoneIK}.ts), so the two agree to
float rounding (tests/fixtures/finish.json holds them to 1e-5)."""

from __future__ import annotations

import math

import numpy as np

from ..geometry.skeleton import NUM_JOINTS, PARENTS

# --- rotations (src/core/rotations.ts conventions: row-major matrices, quaternions (w, x, y, z)) ---


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1], a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def rot6d_to_matrix(d6: np.ndarray) -> np.ndarray:
    """(..., 6) -> (..., 3, 3): Gram-Schmidt on the first two rows (PyTorch3D rotation_6d_to_matrix)."""
    a1, a2 = d6[..., :3], d6[..., 3:6]
    b1 = a1 / np.sqrt(np.sum(a1 * a1, axis=-1, keepdims=True))
    u = a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1
    b2 = u / np.sqrt(np.sum(u * u, axis=-1, keepdims=True))
    return np.stack([b1, b2, _cross(b1, b2)], axis=-2)


def axis_angle_to_matrix_v(v: np.ndarray) -> np.ndarray:
    """(..., 3) rotation vectors -> (..., 3, 3): axis_angle_to_matrix (below) elementwise."""
    v = np.asarray(v, dtype=np.float64)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    t2 = x * x + y * y + z * z
    small = t2 < 1e-10
    t = np.sqrt(np.where(small, 1.0, t2))
    a = np.where(small, 1 - t2 / 6, np.sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24, (1 - np.cos(t)) / np.where(small, 1.0, t2))
    return np.stack([
        np.stack([1 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z], -1),
        np.stack([a * z + b * x * y, 1 - b * (x * x + z * z), -a * x + b * y * z], -1),
        np.stack([-a * y + b * x * z, a * x + b * y * z, 1 - b * (x * x + y * y)], -1),
    ], -2)


def axis_angle_to_quat_v(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    t2 = np.sum(v * v, axis=-1)
    t = np.sqrt(t2)
    k = np.where(t < 1e-4, 0.5 - t2 / 48, np.sin(0.5 * t) / np.where(t < 1e-4, 1.0, t))
    q = np.concatenate([np.cos(0.5 * t)[..., None], v * k[..., None]], axis=-1)
    return np.where(q[..., :1] < 0, -q, q)


def quat_to_axis_angle_v(q: np.ndarray) -> np.ndarray:
    q = np.where(q[..., :1] < 0, -q, q)
    w, xyz = q[..., 0], q[..., 1:]
    s = np.sqrt(np.sum(xyz * xyz, axis=-1))
    angle = 2 * np.arctan2(s, w)
    k = np.where(s < 1e-8, 2 / np.where(s < 1e-8, w, 1.0), angle / np.where(s < 1e-8, 1.0, s))
    return xyz * k[..., None]


def matrix_to_quat_v(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 4): rotations.ts matrixToQuat (Shepperd, its branch order), w >= 0, unit."""
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    tr = m00 + m11 + m22
    c0 = (tr >= m00) & (tr >= m11) & (tr >= m22)
    c1 = ~c0 & (m00 >= m11) & (m00 >= m22)
    c2 = ~c0 & ~c1 & (m11 >= m22)
    s0 = 2 * np.sqrt(np.maximum(1 + tr, 0))
    s1 = 2 * np.sqrt(np.maximum(1 + m00 - m11 - m22, 0))
    s2 = 2 * np.sqrt(np.maximum(1 + m11 - m00 - m22, 0))
    s3 = 2 * np.sqrt(np.maximum(1 + m22 - m00 - m11, 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        q0 = np.stack([0.25 * s0, (m21 - m12) / s0, (m02 - m20) / s0, (m10 - m01) / s0], -1)
        q1 = np.stack([(m21 - m12) / s1, 0.25 * s1, (m01 + m10) / s1, (m02 + m20) / s1], -1)
        q2 = np.stack([(m02 - m20) / s2, (m01 + m10) / s2, 0.25 * s2, (m12 + m21) / s2], -1)
        q3 = np.stack([(m10 - m01) / s3, (m02 + m20) / s3, (m12 + m21) / s3, 0.25 * s3], -1)
    q = np.where(c0[..., None], q0, np.where(c1[..., None], q1, np.where(c2[..., None], q2, q3)))
    q = np.where(q[..., :1] < 0, -q, q)
    return q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True))


def quat_mul_v(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], -1)


def quat_conj_v(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def axis_angle_to_matrix(v) -> np.ndarray:
    """Rodrigues with rotations.ts' Taylor expansion near 0; one rotation vector (3,)."""
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    t2 = x * x + y * y + z * z
    if t2 < 1e-10:
        a, b = 1 - t2 / 6, 0.5 - t2 / 24
    else:
        t = math.sqrt(t2)
        a, b = math.sin(t) / t, (1 - math.cos(t)) / t2
    return np.array([
        [1 - b * (y * y + z * z), -a * z + b * x * y, a * y + b * x * z],
        [a * z + b * x * y, 1 - b * (x * x + z * z), -a * x + b * y * z],
        [-a * y + b * x * z, a * x + b * y * z, 1 - b * (x * x + y * y)],
    ])


# --- the quintic decay (inertialize.ts) ---

def write_decay(x0: float, v0: float, n: float) -> tuple[float, ...]:
    """Bollo's quintic for a magnitude x0 >= 0 closing at rate v0 (per frame) within n frames:
    (x0, v0, a0, t1, A, B, C); all zero for x0 = 0."""
    v = 0.0 if v0 > 0 else v0
    if not (x0 > 0) or not (n > 0):
        return (0.0,) * 7
    t1 = float(n)
    if v < 0:
        t1 = min(t1, -5 * x0 / v)
    if not (t1 > 1e-9):
        t1, v = 1e-9, 0.0
    t2, t3 = t1 * t1, t1 * t1 * t1
    a0 = max(0.0, (-8 * v * t1 - 20 * x0) / t2)
    return (x0, v, a0, t1, -(a0 * t2 + 6 * v * t1 + 12 * x0) / (2 * t3 * t2),
            (3 * a0 * t2 + 16 * v * t1 + 30 * x0) / (2 * t2 * t2), -(3 * a0 * t2 + 12 * v * t1 + 20 * x0) / (2 * t3))


def decay_at(d: tuple[float, ...], t: float) -> float:
    x0, v, a0, t1, A, B, C = d
    if not (x0 > 0) or t >= t1:
        return 0.0
    t2 = t * t
    return ((A * t + B) * t + C) * t2 * t + 0.5 * a0 * t2 + v * t + x0


# --- forward kinematics (kinematics.ts) ---

LEG_JOINTS = (0, 1, 2, 4, 5, 7, 8, 10, 11)
FOOT_JOINTS = (7, 8, 10, 11)


def forward_kinematics(frames: np.ndarray, rest: np.ndarray, joints=None) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (T, 52, 3, 3) and positions (T, 52, 3) of frames (T, 315) for `joints`
    (parents first; default all 52); the others are left zero."""
    f = np.asarray(frames, dtype=np.float64).reshape(-1, 315)
    rest = np.asarray(rest, dtype=np.float64)
    joints = range(NUM_JOINTS) if joints is None else joints
    G = np.zeros((len(f), NUM_JOINTS, 3, 3))
    P = np.zeros((len(f), NUM_JOINTS, 3))
    for j in joints:
        R = rot6d_to_matrix(f[:, 6 * j:6 * j + 6])
        p = PARENTS[j]
        if p < 0:
            G[:, 0] = R
            P[:, 0] = rest[0] + f[:, 312:315]
        else:
            G[:, j] = G[:, p] @ R
            P[:, j] = P[:, p] + np.einsum("tab,b->ta", G[:, p], rest[j] - rest[p])
    return G, P


# --- two-bone leg IK (twoBoneIK.ts) ---

POLE_FORWARD = 0.01
IK_REACH_MARGIN = 1e-4


def _arc(ux, uy, uz, vx, vy, vz) -> tuple[float, ...]:
    """Shortest-arc rotation taking unit u to unit v (row-major 9-tuple): I + K + K^2 / (1 + c)."""
    kx, ky, kz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    c = ux * vx + uy * vy + uz * vz
    f = 1 / (1 + c) if c > -1 + 1e-12 else 0.0
    return (1 - f * (ky * ky + kz * kz), -kz + f * kx * ky, ky + f * kx * kz,
            kz + f * kx * ky, 1 - f * (kx * kx + kz * kz), -kx + f * ky * kz,
            -ky + f * kx * kz, kx + f * ky * kz, 1 - f * (kx * kx + ky * ky))


def solve_leg_ik(frame: np.ndarray, side: int, G: np.ndarray, P: np.ndarray, target) -> float:
    """Moves the ankle of leg `side` (0 left, 1 right) of one frame (315,) in place to `target`:
    new hip and knee rotations, the ankle keeps its world rotation. G (52, 3, 3), P (52, 3) from
    forward_kinematics of that frame. Returns the distance left to the target."""
    hip, knee, ankle = 1 + side, 4 + side, 7 + side
    ax, ay, az = P[hip].tolist()
    kx_, ky_, kz_ = P[knee].tolist()
    nx_, ny_, nz_ = P[ankle].tolist()
    bx, by, bz = kx_ - ax, ky_ - ay, kz_ - az
    cx, cy, cz = nx_ - kx_, ny_ - ky_, nz_ - kz_
    l1, l2 = math.sqrt(bx * bx + by * by + bz * bz), math.sqrt(cx * cx + cy * cy + cz * cz)
    tx, ty, tz = (float(v) for v in target)
    dx, dy, dz = tx - ax, ty - ay, tz - az
    d0 = math.sqrt(dx * dx + dy * dy + dz * dz)
    if not (l1 > 1e-6 and l2 > 1e-6 and d0 > 1e-6):
        return d0
    ux, uy, uz = dx / d0, dy / d0, dz / d0
    d = min(l1 + l2 - IK_REACH_MARGIN, max(abs(l1 - l2) + IK_REACH_MARGIN, d0))
    Gp = G[0]
    fx, fy, fz = float(Gp[0, 2]), float(Gp[1, 2]), float(Gp[2, 2])
    bu = bx * ux + by * uy + bz * uz
    fu = fx * ux + fy * uy + fz * uz
    px = bx - bu * ux + POLE_FORWARD * (fx - fu * ux)
    py = by - bu * uy + POLE_FORWARD * (fy - fu * uy)
    pz = bz - bu * uz + POLE_FORWARD * (fz - fu * uz)
    pn = math.sqrt(px * px + py * py + pz * pz)
    if not (pn > 1e-9):
        px, py, pz = uy, -ux, 0.0
        pn = math.sqrt(px * px + py * py)
        if not (pn > 1e-9):
            px, py, pz, pn = 1.0, 0.0, 0.0, 1.0
    px, py, pz = px / pn, py / pn, pz / pn
    cos_a = min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)))
    sin_a = math.sqrt(max(0.0, 1 - cos_a * cos_a))
    nbx, nby, nbz = cos_a * ux + sin_a * px, cos_a * uy + sin_a * py, cos_a * uz + sin_a * pz
    R1 = np.array(_arc(bx / l1, by / l1, bz / l1, nbx, nby, nbz)).reshape(3, 3)
    sx, sy, sz = (R1 @ np.array([cx, cy, cz])).tolist()
    ex, ey, ez = d * ux - l1 * nbx, d * uy - l1 * nby, d * uz - l1 * nbz
    en = math.sqrt(ex * ex + ey * ey + ez * ez)
    R2 = np.array(_arc(sx / l2, sy / l2, sz / l2, ex / en, ey / en, ez / en)).reshape(3, 3)
    Gh = R1 @ G[hip]
    Gk = (R2 @ R1) @ G[knee]
    frame[6 * hip:6 * hip + 6] = (G[PARENTS[hip]].T @ Gh)[:2].reshape(6)
    frame[6 * knee:6 * knee + 6] = (Gh.T @ Gk)[:2].reshape(6)
    frame[6 * ankle:6 * ankle + 6] = (Gk.T @ G[ankle])[:2].reshape(6)
    return abs(d0 - d)
