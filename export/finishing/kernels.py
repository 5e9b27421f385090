"""The numerical pieces of motion finishing, numpy float64, line for line the TypeScript ones
(src/core/rotations.ts, src/core/finish/{inertialize,contacts,twoBoneIK}.ts), so the two agree to
float rounding (tests/fixtures/finish.json holds them to 1e-5)."""

from __future__ import annotations

import math

import numpy as np

from ..geometry.skeleton import NUM_JOINTS, PARENTS

# --- rotations (src/core/rotations.ts conventions: row-major matrices, quaternions (w, x, y, z)) ---


def rot6d_to_matrix(d6: np.ndarray) -> np.ndarray:
    """(..., 6) -> (..., 3, 3): Gram-Schmidt on the first two rows (PyTorch3D rotation_6d_to_matrix)."""
    a1, a2 = d6[..., :3], d6[..., 3:6]
    b1 = a1 / np.linalg.norm(a1, axis=-1, keepdims=True)
    u = a2 - np.sum(b1 * a2, axis=-1, keepdims=True) * b1
    b2 = u / np.linalg.norm(u, axis=-1, keepdims=True)
    return np.stack([b1, b2, np.cross(b1, b2)], axis=-2)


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


def axis_angle_to_quat(v) -> np.ndarray:
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    t2 = x * x + y * y + z * z
    t = math.sqrt(t2)
    k = 0.5 - t2 / 48 if t < 1e-4 else math.sin(0.5 * t) / t
    q = np.array([math.cos(0.5 * t), x * k, y * k, z * k])
    return -q if q[0] < 0 else q


def quat_to_axis_angle(q) -> np.ndarray:
    w, x, y, z = (float(c) for c in q)
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    angle = 2 * math.atan2(s, w)
    k = 2 / w if s < 1e-8 else angle / s
    return np.array([x * k, y * k, z * k])


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Shepperd's method with rotations.ts' branch order; w >= 0, unit."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = (float(c) for c in m.reshape(9))
    tr = m00 + m11 + m22
    if tr >= m00 and tr >= m11 and tr >= m22:
        s = 2 * math.sqrt(max(1 + tr, 0))
        q = [0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s]
    elif m00 >= m11 and m00 >= m22:
        s = 2 * math.sqrt(max(1 + m00 - m11 - m22, 0))
        q = [(m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s]
    elif m11 >= m22:
        s = 2 * math.sqrt(max(1 + m11 - m00 - m22, 0))
        q = [(m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s]
    else:
        s = 2 * math.sqrt(max(1 + m22 - m00 - m11, 0))
        q = [(m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s]
    q = np.array(q)
    if q[0] < 0:
        q = -q
    return q / np.linalg.norm(q)


def quat_mul(a, b) -> np.ndarray:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def quat_conj(q) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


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


def _arc(u, v) -> np.ndarray:
    """Shortest-arc rotation taking unit u to unit v: I + K + K^2 / (1 + c)."""
    k = np.cross(u, v)
    c = float(np.dot(u, v))
    f = 1 / (1 + c) if c > -1 + 1e-12 else 0.0
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    kx, ky, kz = k
    K2 = np.array([[-(ky * ky + kz * kz), kx * ky, kx * kz], [kx * ky, -(kx * kx + kz * kz), ky * kz],
                   [kx * kz, ky * kz, -(kx * kx + ky * ky)]])
    return np.eye(3) + K + f * K2


def solve_leg_ik(frame: np.ndarray, side: int, G: np.ndarray, P: np.ndarray, target) -> float:
    """Moves the ankle of leg `side` (0 left, 1 right) of one frame (315,) in place to `target`:
    new hip and knee rotations, the ankle keeps its world rotation. G (52, 3, 3), P (52, 3) from
    forward_kinematics of that frame. Returns the distance left to the target."""
    hip, knee, ankle = 1 + side, 4 + side, 7 + side
    a = P[hip]
    b = P[knee] - a
    c = P[ankle] - P[knee]
    l1, l2 = float(np.linalg.norm(b)), float(np.linalg.norm(c))
    dvec = np.asarray(target, dtype=np.float64) - a
    d0 = float(np.linalg.norm(dvec))
    if not (l1 > 1e-6 and l2 > 1e-6 and d0 > 1e-6):
        return d0
    u = dvec / d0
    d = min(l1 + l2 - IK_REACH_MARGIN, max(abs(l1 - l2) + IK_REACH_MARGIN, d0))
    fwd = G[0][:, 2]
    pole = b - np.dot(b, u) * u + POLE_FORWARD * (fwd - np.dot(fwd, u) * u)
    pn = float(np.linalg.norm(pole))
    if not (pn > 1e-9):
        pole = np.array([u[1], -u[0], 0.0])
        pn = float(np.linalg.norm(pole))
        if not (pn > 1e-9):
            pole, pn = np.array([1.0, 0.0, 0.0]), 1.0
    pole = pole / pn
    cos_a = min(1.0, max(-1.0, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)))
    sin_a = math.sqrt(max(0.0, 1 - cos_a * cos_a))
    nb = cos_a * u + sin_a * pole
    R1 = _arc(b / l1, nb)
    shin = R1 @ c
    e = d * u - l1 * nb
    R2 = _arc(shin / l2, e / np.linalg.norm(e))
    Gh = R1 @ G[hip]
    Gk = (R2 @ R1) @ G[knee]
    frame[6 * hip:6 * hip + 6] = (G[PARENTS[hip]].T @ Gh)[:2].reshape(6)
    frame[6 * knee:6 * knee + 6] = (Gh.T @ Gk)[:2].reshape(6)
    frame[6 * ankle:6 * ankle + 6] = (Gk.T @ G[ankle])[:2].reshape(6)
    return abs(d0 - d)
