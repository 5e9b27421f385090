"""Face-front and zero canonicalization of motion windows (DESIGN §4), with inverses.

frames (..., T, 315), anchor: an int or an integer tensor of shape (...,) (one anchor per batch item).
  face-front: R_a = Rz(a) Ry(b) Rx(c) (ZYX), C = Rz(a)^T  (removes yaw only; pitch and roll stay)
  zero:       C = R_a^T                                    (the ablation: wipes pitch and roll too)
  every frame: R_i' = C R_i, x_i' = C (x_i - x_a); the 51 joint rotations are unchanged.
  inverse:     R_i = C^T R_i', x_i = C^T x_i' + x_a.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from . import frame as frame_mod
from . import rotations as rot

Tensor = torch.Tensor


class Canonicalized(NamedTuple):
    frames: Tensor   # (..., T, 315) canonical frames
    C: Tensor        # (..., 3, 3) the rotation applied to every frame
    origin: Tensor   # (..., 3) the anchor translation x_a (needed to invert)


def _frames(frames, fn: str) -> Tensor:
    if isinstance(frames, np.ndarray):
        frames = torch.from_numpy(np.ascontiguousarray(frames))
    if not isinstance(frames, torch.Tensor) or not torch.is_floating_point(frames):
        raise TypeError(f"canonicalize.{fn}: frames must be a float tensor or array")
    if frames.dim() < 2 or frames.shape[-1] != frame_mod.FRAME_DIM:
        raise ValueError(f"canonicalize.{fn}: frames must be (..., T, 315), got {tuple(frames.shape)}")
    return frames


def anchor_frame(frames: Tensor, anchor) -> Tensor:
    """Pick frames[..., anchor, :] with an int or per-batch-item integer anchor (...,) -> (..., 315)."""
    frames = _frames(frames, "anchor_frame")
    t = frames.shape[-2]
    batch = frames.shape[:-2]
    a = torch.as_tensor(anchor, device=frames.device)
    if a.is_floating_point() or a.dtype == torch.bool:
        raise TypeError(f"canonicalize.anchor_frame: anchor must be integer, got {a.dtype}")
    a = a.long()
    if a.dim() > 0 and tuple(a.shape) != tuple(batch):
        raise ValueError(f"canonicalize.anchor_frame: anchor shape {tuple(a.shape)} must be () or {tuple(batch)}")
    if a.numel() and (int(a.min()) < -t or int(a.max()) >= t):
        raise ValueError(f"canonicalize.anchor_frame: anchor {a.tolist()} out of range for T = {t}")
    a = torch.remainder(a, t).expand(batch)
    index = a[..., None, None].expand(batch + (1, frame_mod.FRAME_DIM))  # (..., 1, 315)
    return torch.gather(frames, -2, index).squeeze(-2)


def face_front_matrix(anchor_rotation: Tensor) -> Tensor:
    """C = Rz(yaw)^T for the ZYX yaw of the anchor's global rotation (..., 3, 3)."""
    return rot.rot_z(rot.yaw_zyx(anchor_rotation)).transpose(-1, -2)


def apply(frames: Tensor, C: Tensor, origin: Tensor) -> Tensor:
    """R_i' = C R_i, x_i' = C (x_i - origin) for frames (..., T, 315), C (..., 3, 3), origin (..., 3)."""
    frames = _frames(frames, "apply")
    C = C.to(frames.dtype)
    r = frame_mod.global_rotation(frames)  # (..., T, 3, 3)
    x = frame_mod.translation(frames) - origin.to(frames.dtype)[..., None, :]  # (..., T, 3)
    r_new = C[..., None, :, :] @ r
    x_new = (C[..., None, :, :] @ x[..., None])[..., 0]
    return frame_mod.with_global(frames, r_new, x_new)


def uncanonicalize(frames: Tensor, C: Tensor, origin: Tensor) -> Tensor:
    """Inverse of apply: R_i = C^T R_i', x_i = C^T x_i' + origin."""
    frames = _frames(frames, "uncanonicalize")
    Ct = C.to(frames.dtype).transpose(-1, -2)
    r = Ct[..., None, :, :] @ frame_mod.global_rotation(frames)
    x = (Ct[..., None, :, :] @ frame_mod.translation(frames)[..., None])[..., 0] + origin.to(frames.dtype)[..., None, :]
    return frame_mod.with_global(frames, r, x)


def face_front(frames: Tensor, anchor) -> Canonicalized:
    """Face-front canonicalization about the anchor frame (yaw removed, pitch/roll kept)."""
    frames = _frames(frames, "face_front")
    a = anchor_frame(frames, anchor)
    C = face_front_matrix(frame_mod.global_rotation(a))
    origin = frame_mod.translation(a)
    return Canonicalized(apply(frames, C, origin), C, origin)


def zero(frames: Tensor, anchor) -> Canonicalized:
    """Zero canonicalization about the anchor frame (its global rotation becomes identity)."""
    frames = _frames(frames, "zero")
    a = anchor_frame(frames, anchor)
    C = frame_mod.global_rotation(a).transpose(-1, -2)
    origin = frame_mod.translation(a)
    return Canonicalized(apply(frames, C, origin), C, origin)
