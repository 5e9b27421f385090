"""Rotation conversions in torch, batched over leading dims, differentiable, any float dtype.

Conventions (docs/contracts.md): matrices act on column vectors (v' = R v); quaternions are
(w, x, y, z) with w >= 0; 6D is the first two ROWS of the matrix (PyTorch3D); Euler "ZYX" means
R = Rz(a) Ry(b) Rx(c) stored as [a, b, c]; axis-angle is axis * angle with angle in [0, pi].

Every public function also accepts numpy arrays and then returns numpy arrays.
"""

from __future__ import annotations

import functools
from typing import Callable

import numpy as np
import torch

Tensor = torch.Tensor


def _numpy_compat(fn: Callable) -> Callable:
    """Let fn take numpy arrays (converted to torch, float64 kept) and return numpy arrays."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if not any(isinstance(a, np.ndarray) for a in args):
            return fn(*args, **kwargs)
        targs = [torch.from_numpy(np.ascontiguousarray(a)) if isinstance(a, np.ndarray) else a
                 for a in args]
        out = fn(*targs, **kwargs)
        if isinstance(out, tuple):
            return tuple(o.detach().cpu().numpy() for o in out)
        return out.detach().cpu().numpy()

    return wrapper


def _check(x: Tensor, tail: tuple[int, ...], fn: str) -> None:
    if not isinstance(x, torch.Tensor):
        raise TypeError(f"rotations.{fn}: expected a torch tensor or numpy array, got {type(x).__name__}")
    if not torch.is_floating_point(x):
        raise TypeError(f"rotations.{fn}: expected a floating dtype, got {x.dtype}")
    if tuple(x.shape[x.dim() - len(tail):]) != tail or x.dim() < len(tail):
        raise ValueError(f"rotations.{fn}: expected shape (..., {', '.join(map(str, tail))}), "
                         f"got {tuple(x.shape)}")


def _small(dtype: torch.dtype) -> float:
    return float(torch.finfo(dtype).eps)


# ----------------------------------------------------------------------------------------------
# elementary rotations
# ----------------------------------------------------------------------------------------------

def _elementary(angle: Tensor, axis: int) -> Tensor:
    c, s = torch.cos(angle), torch.sin(angle)
    one, zero = torch.ones_like(angle), torch.zeros_like(angle)
    if axis == 0:
        rows = (one, zero, zero, zero, c, -s, zero, s, c)
    elif axis == 1:
        rows = (c, zero, s, zero, one, zero, -s, zero, c)
    else:
        rows = (c, -s, zero, s, c, zero, zero, zero, one)
    return torch.stack(rows, dim=-1).reshape(angle.shape + (3, 3))  # (...,) -> (..., 3, 3)


@_numpy_compat
def rot_x(angle: Tensor) -> Tensor:
    """Rotation about x by angle (radians), (...,) -> (..., 3, 3)."""
    return _elementary(torch.as_tensor(angle, dtype=torch.get_default_dtype())
                       if not isinstance(angle, torch.Tensor) else angle, 0)


@_numpy_compat
def rot_y(angle: Tensor) -> Tensor:
    """Rotation about y by angle (radians), (...,) -> (..., 3, 3)."""
    return _elementary(torch.as_tensor(angle, dtype=torch.get_default_dtype())
                       if not isinstance(angle, torch.Tensor) else angle, 1)


@_numpy_compat
def rot_z(angle: Tensor) -> Tensor:
    """Rotation about z by angle (radians), (...,) -> (..., 3, 3)."""
    return _elementary(torch.as_tensor(angle, dtype=torch.get_default_dtype())
                       if not isinstance(angle, torch.Tensor) else angle, 2)


# ----------------------------------------------------------------------------------------------
# axis-angle
# ----------------------------------------------------------------------------------------------

def _skew(v: Tensor) -> Tensor:
    x, y, z = v.unbind(-1)
    zero = torch.zeros_like(x)
    return torch.stack((zero, -z, y, z, zero, -x, -y, x, zero), -1).reshape(v.shape[:-1] + (3, 3))


@_numpy_compat
def axis_angle_to_matrix(aa: Tensor) -> Tensor:
    """Rodrigues: (..., 3) rotation vectors -> (..., 3, 3). Series expansion near angle 0."""
    _check(aa, (3,), "axis_angle_to_matrix")
    theta2 = (aa * aa).sum(-1)
    small = theta2 < _small(aa.dtype)
    theta = torch.sqrt(torch.where(small, torch.ones_like(theta2), theta2))
    # A = sin(t)/t, B = (1 - cos t)/t^2 = 2 sin^2(t/2)/t^2 (no cancellation for small t)
    a = torch.where(small, 1.0 - theta2 / 6.0, torch.sin(theta) / theta)
    half = torch.sin(theta / 2.0)
    b = torch.where(small, 0.5 - theta2 / 24.0, 2.0 * half * half / torch.where(small, torch.ones_like(theta2), theta2))
    k = _skew(aa)
    eye = torch.eye(3, dtype=aa.dtype, device=aa.device).expand(k.shape)
    return eye + a[..., None, None] * k + b[..., None, None] * (k @ k)


@_numpy_compat
def matrix_to_axis_angle(m: Tensor) -> Tensor:
    """(..., 3, 3) -> (..., 3) rotation vector with angle in [0, pi]; robust near 0 and pi."""
    _check(m, (3, 3), "matrix_to_axis_angle")
    return quaternion_to_axis_angle(matrix_to_quaternion(m))


@_numpy_compat
def quaternion_to_axis_angle(q: Tensor) -> Tensor:
    """(..., 4) quaternion (w, x, y, z) -> (..., 3) rotation vector, angle in [0, pi]."""
    _check(q, (4,), "quaternion_to_axis_angle")
    q = _canonical_sign(q / torch.linalg.vector_norm(q, dim=-1, keepdim=True))
    w, v = q[..., 0], q[..., 1:]
    n2 = (v * v).sum(-1)
    small = n2 < _small(q.dtype)
    n = torch.sqrt(torch.where(small, torch.ones_like(n2), n2))
    w_safe = torch.where(small, w, torch.ones_like(w))
    # angle / |v| = 2 atan2(n, w) / n  ->  2/w (1 - n^2 / (3 w^2)) for small n (w ~ 1 there)
    factor = torch.where(small, 2.0 / w_safe * (1.0 - n2 / (3.0 * w_safe * w_safe)),
                         2.0 * torch.atan2(n, w) / n)
    return v * factor[..., None]


@_numpy_compat
def axis_angle_to_quaternion(aa: Tensor) -> Tensor:
    """(..., 3) rotation vector -> (..., 4) unit quaternion (w, x, y, z), w >= 0."""
    _check(aa, (3,), "axis_angle_to_quaternion")
    theta2 = (aa * aa).sum(-1)
    small = theta2 < _small(aa.dtype)
    theta = torch.sqrt(torch.where(small, torch.ones_like(theta2), theta2))
    s = torch.where(small, 0.5 - theta2 / 48.0, torch.sin(theta / 2.0) / theta)
    w = torch.where(small, 1.0 - theta2 / 8.0, torch.cos(theta / 2.0))
    return _canonical_sign(torch.cat((w[..., None], aa * s[..., None]), -1))


# ----------------------------------------------------------------------------------------------
# quaternions
# ----------------------------------------------------------------------------------------------

def _canonical_sign(q: Tensor) -> Tensor:
    return torch.where(q[..., :1] < 0, -q, q)


@_numpy_compat
def quaternion_to_matrix(q: Tensor) -> Tensor:
    """(..., 4) quaternion (w, x, y, z), any non-zero norm -> (..., 3, 3)."""
    _check(q, (4,), "quaternion_to_matrix")
    w, x, y, z = q.unbind(-1)
    s = 2.0 / (q * q).sum(-1)
    m = (
        1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w),
        s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w),
        s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y),
    )
    return torch.stack(m, -1).reshape(q.shape[:-1] + (3, 3))  # (..., 9) -> (..., 3, 3)


@_numpy_compat
def matrix_to_quaternion(m: Tensor) -> Tensor:
    """(..., 3, 3) -> (..., 4) unit quaternion (w, x, y, z), w >= 0 (Shepperd's method)."""
    _check(m, (3, 3), "matrix_to_quaternion")
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    # 4 * (w^2, x^2, y^2, z^2); the largest gives the best-conditioned branch
    d = torch.stack((1 + m00 + m11 + m22, 1 + m00 - m11 - m22,
                     1 - m00 + m11 - m22, 1 - m00 - m11 + m22), -1)
    s = torch.sqrt(torch.clamp(d, min=_small(m.dtype)))  # (..., 4) = 2 * |component|
    cand = torch.stack((
        torch.stack((s[..., 0] ** 2, m21 - m12, m02 - m20, m10 - m01), -1),
        torch.stack((m21 - m12, s[..., 1] ** 2, m01 + m10, m02 + m20), -1),
        torch.stack((m02 - m20, m01 + m10, s[..., 2] ** 2, m12 + m21), -1),
        torch.stack((m10 - m01, m02 + m20, m12 + m21, s[..., 3] ** 2), -1),
    ), -2) / (2.0 * s[..., :, None])  # (..., 4 branches, 4 components)
    best = d.argmax(-1)  # (...,)
    q = torch.gather(cand, -2, best[..., None, None].expand(best.shape + (1, 4))).squeeze(-2)
    q = q / torch.linalg.vector_norm(q, dim=-1, keepdim=True)
    return _canonical_sign(q)


@_numpy_compat
def quaternion_multiply(a: Tensor, b: Tensor) -> Tensor:
    """Hamilton product a * b of (..., 4) quaternions (w, x, y, z); matrix(a*b) = matrix(a) matrix(b)."""
    _check(a, (4,), "quaternion_multiply")
    _check(b, (4,), "quaternion_multiply")
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack((
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ), -1)


@_numpy_compat
def quaternion_slerp(q0: Tensor, q1: Tensor, t: Tensor | float) -> Tensor:
    """Shortest-path spherical interpolation of unit quaternions (..., 4) at t (broadcast to (...,)).

    t = 0 gives q0, t = 1 gives q1 (up to sign). Falls back to normalised lerp when q0 ~ q1.
    """
    _check(q0, (4,), "quaternion_slerp")
    _check(q1, (4,), "quaternion_slerp")
    t = torch.as_tensor(t, dtype=q0.dtype, device=q0.device)
    dot = (q0 * q1).sum(-1)
    q1 = torch.where(dot[..., None] < 0, -q1, q1)
    dot = dot.abs().clamp(max=1.0)
    near = dot > 1.0 - 1e3 * _small(q0.dtype)
    omega = torch.acos(torch.where(near, torch.zeros_like(dot), dot))
    sin_omega = torch.where(near, torch.ones_like(dot), torch.sin(omega))
    w0 = torch.where(near, 1.0 - t, torch.sin((1.0 - t) * omega) / sin_omega)
    w1 = torch.where(near, t * torch.ones_like(dot), torch.sin(t * omega) / sin_omega)
    q = w0[..., None] * q0 + w1[..., None] * q1
    return q / torch.linalg.vector_norm(q, dim=-1, keepdim=True)


# ----------------------------------------------------------------------------------------------
# 6D (PyTorch3D rows)
# ----------------------------------------------------------------------------------------------

@_numpy_compat
def matrix_to_rot6d(m: Tensor) -> Tensor:
    """(..., 3, 3) -> (..., 6): first two rows, row-major [R00 R01 R02 R10 R11 R12]."""
    _check(m, (3, 3), "matrix_to_rot6d")
    return m[..., :2, :].reshape(m.shape[:-2] + (6,))  # (..., 2, 3) -> (..., 6)


@_numpy_compat
def rot6d_to_matrix(d6: Tensor) -> Tensor:
    """(..., 6) -> (..., 3, 3) by Gram-Schmidt on the two rows; rows b1, b2, b1 x b2."""
    _check(d6, (6,), "rot6d_to_matrix")
    eps = _small(d6.dtype)
    a1, a2 = d6[..., :3], d6[..., 3:]
    b1 = a1 / torch.linalg.vector_norm(a1, dim=-1, keepdim=True).clamp(min=eps)
    u2 = a2 - (b1 * a2).sum(-1, keepdim=True) * b1
    b2 = u2 / torch.linalg.vector_norm(u2, dim=-1, keepdim=True).clamp(min=eps)
    b3 = torch.linalg.cross(b1, b2, dim=-1)
    return torch.stack((b1, b2, b3), -2)


# ----------------------------------------------------------------------------------------------
# Euler ZYX
# ----------------------------------------------------------------------------------------------

@_numpy_compat
def euler_zyx_to_matrix(e: Tensor) -> Tensor:
    """(..., 3) angles [a, b, c] -> Rz(a) Ry(b) Rx(c)."""
    _check(e, (3,), "euler_zyx_to_matrix")
    return _elementary(e[..., 0], 2) @ _elementary(e[..., 1], 1) @ _elementary(e[..., 2], 0)


@_numpy_compat
def matrix_to_euler_zyx(m: Tensor) -> Tensor:
    """(..., 3, 3) -> (..., 3) [a, b, c] with R = Rz(a) Ry(b) Rx(c), b in [-pi/2, pi/2].

    a, c in (-pi, pi]. At gimbal lock (|b| = pi/2) c is set to 0 and a absorbs the rotation.
    """
    _check(m, (3, 3), "matrix_to_euler_zyx")
    cos_b = torch.sqrt(m[..., 0, 0] ** 2 + m[..., 1, 0] ** 2)
    b = torch.atan2(-m[..., 2, 0], cos_b)
    lock = cos_b < 1e3 * _small(m.dtype)
    a = torch.where(lock, torch.atan2(-m[..., 0, 1], m[..., 1, 1]), torch.atan2(m[..., 1, 0], m[..., 0, 0]))
    c = torch.where(lock, torch.zeros_like(b), torch.atan2(m[..., 2, 1], m[..., 2, 2]))
    return torch.stack((a, b, c), -1)


@_numpy_compat
def yaw_zyx(m: Tensor) -> Tensor:
    """(..., 3, 3) -> (...,) the Z angle a of the ZYX decomposition (yaw about world up)."""
    return matrix_to_euler_zyx(m)[..., 0]
