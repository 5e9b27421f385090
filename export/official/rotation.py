"""Rotation conversions used by the official-MultiAct replica and its ONNX wrapper.

All functions are plain torch ops that export to ONNX (no Cross, no data-dependent shapes) and work
on any leading batch shape. Two 6D conventions meet here:
- ours (docs/contracts.md, PyTorch3D `matrix_to_rotation_6d`): the first two ROWS, row-major
  [R00, R01, R02, R10, R11, R12];
- the official decoder's output convention (MultiAct_RELEASE data/datautils/transforms.py,
  `rot6d_to_axis_angle`): the 6 numbers are read as a 3x2 matrix whose two COLUMNS are
  Gram-Schmidt-orthonormalised, i.e. a1 = x[0::2], a2 = x[1::2], and b1, b2, b3 become the columns.
"""

from __future__ import annotations

import torch

_NORM_EPS = 1e-12  # F.normalize's default eps (the official code uses F.normalize)


def _normalize(v: torch.Tensor) -> torch.Tensor:
    """v [..., 3] / max(|v|, 1e-12), as torch.nn.functional.normalize."""
    return v / torch.clamp(torch.linalg.vector_norm(v, dim=-1, keepdim=True), min=_NORM_EPS)


def _cross(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """a x b for [..., 3] tensors (written out: ONNX has no cross-product op)."""
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return torch.stack((ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx), dim=-1)


def _gram_schmidt(a1: torch.Tensor, a2: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Orthonormal b1, b2, b3 [..., 3] from two raw vectors a1, a2 [..., 3]."""
    b1 = _normalize(a1)
    b2 = _normalize(a2 - (b1 * a2).sum(dim=-1, keepdim=True) * b1)
    return b1, b2, _cross(b1, b2)


def rot6d_rows_to_matrix(x: torch.Tensor) -> torch.Tensor:
    """Our 6D [..., 6] (first two rows) -> rotation matrices [..., 3, 3] (rows b1, b2, b3)."""
    b1, b2, b3 = _gram_schmidt(x[..., 0:3], x[..., 3:6])
    return torch.stack((b1, b2, b3), dim=-2)


def matrix_to_rot6d_rows(m: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [..., 3, 3] -> our 6D [..., 6] (first two rows, row-major)."""
    return torch.cat((m[..., 0, :], m[..., 1, :]), dim=-1)


def official_rot6d_to_matrix(x: torch.Tensor) -> torch.Tensor:
    """Official decoder 6D [..., 6] -> matrices [..., 3, 3]: columns from x[0::2] and x[1::2]."""
    a1 = torch.stack((x[..., 0], x[..., 2], x[..., 4]), dim=-1)  # [..., 3]
    a2 = torch.stack((x[..., 1], x[..., 3], x[..., 5]), dim=-1)  # [..., 3]
    b1, b2, b3 = _gram_schmidt(a1, a2)
    return torch.stack((b1, b2, b3), dim=-1)  # b_i are the columns


def axis_angle_to_matrix(aa: torch.Tensor) -> torch.Tensor:
    """Rotation vectors [..., 3] -> matrices [..., 3, 3] via the unit quaternion (as PyTorch3D).

    sin(theta/2)/theta uses its Taylor series below 1e-6 rad, so aa = 0 gives the identity exactly.
    """
    angle = torch.linalg.vector_norm(aa, dim=-1, keepdim=True)  # [..., 1]
    half = 0.5 * angle
    small = angle.abs() < 1e-6
    safe = torch.where(small, torch.ones_like(angle), angle)
    k = torch.where(small, 0.5 - angle * angle / 48.0, torch.sin(half) / safe)
    w = torch.cos(half)[..., 0]
    x, y, z = (aa * k).unbind(-1)
    two_s = 2.0 / (w * w + x * x + y * y + z * z)
    rows = (
        torch.stack((1 - two_s * (y * y + z * z), two_s * (x * y - z * w), two_s * (x * z + y * w)), -1),
        torch.stack((two_s * (x * y + z * w), 1 - two_s * (x * x + z * z), two_s * (y * z - x * w)), -1),
        torch.stack((two_s * (x * z - y * w), two_s * (y * z + x * w), 1 - two_s * (x * x + y * y)), -1),
    )
    return torch.stack(rows, dim=-2)


def matrix_to_quaternion(m: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [..., 3, 3] -> unit quaternions (w, x, y, z) [..., 4], w >= 0.

    Shepperd's method: of the four algebraically equal formulas, the one with the largest
    denominator (4w^2, 4x^2, 4y^2 or 4z^2) is used, so it stays accurate near angle pi.
    """
    r00, r01, r02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    r10, r11, r12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    r20, r21, r22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    t = torch.stack(
        (1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22), dim=-1
    )  # [..., 4] = 4w^2, 4x^2, 4y^2, 4z^2
    cand = torch.stack(
        (
            torch.stack((t[..., 0], r21 - r12, r02 - r20, r10 - r01), -1),
            torch.stack((r21 - r12, t[..., 1], r01 + r10, r02 + r20), -1),
            torch.stack((r02 - r20, r01 + r10, t[..., 2], r12 + r21), -1),
            torch.stack((r10 - r01, r02 + r20, r12 + r21, t[..., 3]), -1),
        ),
        dim=-2,
    )  # [..., 4 candidates, 4]
    cand = cand / (2.0 * torch.sqrt(torch.clamp(t, min=1e-12)))[..., None]
    best = torch.argmax(t, dim=-1, keepdim=True)  # [..., 1]
    idx = best[..., None].expand(best.shape[:-1] + (1, 4))
    q = torch.gather(cand, -2, idx)[..., 0, :]  # [..., 4]
    q = q / torch.linalg.vector_norm(q, dim=-1, keepdim=True)
    sign = torch.where(q[..., :1] < 0, -torch.ones_like(q[..., :1]), torch.ones_like(q[..., :1]))
    return q * sign


def matrix_to_axis_angle(m: torch.Tensor) -> torch.Tensor:
    """Rotation matrices [..., 3, 3] -> rotation vectors [..., 3], angle in [0, pi].

    angle = 2 atan2(|v|, w) of the w >= 0 quaternion (accurate at 0 and at pi); at exactly pi the
    axis sign is the quaternion's (inherent ambiguity of axis-angle there).
    """
    q = matrix_to_quaternion(m)
    w, v = q[..., :1], q[..., 1:]
    s = torch.linalg.vector_norm(v, dim=-1, keepdim=True)  # sin(angle/2)
    angle = 2.0 * torch.atan2(s, w)
    small = s < 1e-6
    factor = torch.where(small, 2.0 / torch.clamp(w, min=0.5), angle / torch.where(small, torch.ones_like(s), s))
    return v * factor
