"""The 315-d motion frame: [0:6] global 6D, [6:312] joints 1..51 local 6D, [312:315] translation.

Also converts AMASS-style axis-angle poses (..., 156) + trans (..., 3) to and from frames.
"""

from __future__ import annotations

import numpy as np
import torch

from . import rotations as rot
from .skeleton import NUM_JOINTS

FRAME_DIM = 315
ROT6D_SLICE = slice(0, 312)
TRANS_SLICE = slice(312, 315)
NUM_LOCAL = NUM_JOINTS - 1  # 51

Tensor = torch.Tensor


def _as_tensor(x, name: str, fn: str) -> Tensor:
    if isinstance(x, np.ndarray):
        x = torch.from_numpy(np.ascontiguousarray(x))
    if not isinstance(x, torch.Tensor) or not torch.is_floating_point(x):
        raise TypeError(f"frame.{fn}: {name} must be a float tensor or array, got "
                        f"{getattr(x, 'dtype', type(x).__name__)}")
    return x


def _check_frames(frames: Tensor, fn: str) -> Tensor:
    frames = _as_tensor(frames, "frames", fn)
    if frames.dim() < 1 or frames.shape[-1] != FRAME_DIM:
        raise ValueError(f"frame.{fn}: expected frames of shape (..., {FRAME_DIM}), got {tuple(frames.shape)}")
    return frames


def pack(rotations: Tensor, trans: Tensor) -> Tensor:
    """Rotations (..., 52, 3, 3) (index 0 = global, 1..51 local) + trans (..., 3) -> (..., 315)."""
    rotations = _as_tensor(rotations, "rotations", "pack")
    trans = _as_tensor(trans, "trans", "pack")
    if rotations.shape[-3:] != (NUM_JOINTS, 3, 3):
        raise ValueError(f"frame.pack: rotations must be (..., 52, 3, 3), got {tuple(rotations.shape)}")
    if trans.shape[-1] != 3 or trans.shape[:-1] != rotations.shape[:-3]:
        raise ValueError(f"frame.pack: trans must be {tuple(rotations.shape[:-3]) + (3,)}, got {tuple(trans.shape)}")
    d6 = rot.matrix_to_rot6d(rotations).reshape(rotations.shape[:-3] + (NUM_JOINTS * 6,))  # (..., 52, 6) -> (..., 312)
    return torch.cat((d6, trans.to(d6.dtype)), -1)


def unpack(frames: Tensor) -> tuple[Tensor, Tensor]:
    """(..., 315) -> rotations (..., 52, 3, 3) via Gram-Schmidt (0 = global), trans (..., 3)."""
    frames = _check_frames(frames, "unpack")
    d6 = frames[..., ROT6D_SLICE].reshape(frames.shape[:-1] + (NUM_JOINTS, 6))  # (..., 312) -> (..., 52, 6)
    return rot.rot6d_to_matrix(d6), frames[..., TRANS_SLICE]


def global_rotation(frames: Tensor) -> Tensor:
    """(..., 315) -> (..., 3, 3) global orientation."""
    frames = _check_frames(frames, "global_rotation")
    return rot.rot6d_to_matrix(frames[..., 0:6])


def translation(frames: Tensor) -> Tensor:
    """(..., 315) -> (..., 3)."""
    return _check_frames(frames, "translation")[..., TRANS_SLICE]


def with_global(frames: Tensor, global_rot: Tensor, trans: Tensor) -> Tensor:
    """Replace the global orientation (..., 3, 3) and translation (..., 3); joints unchanged."""
    frames = _check_frames(frames, "with_global")
    return torch.cat((rot.matrix_to_rot6d(global_rot).to(frames.dtype), frames[..., 6:312],
                      trans.to(frames.dtype)), -1)


def from_axis_angle(poses: Tensor, trans: Tensor) -> Tensor:
    """AMASS poses (..., 156) axis-angle (global, 21 body, 30 hand joints) + trans (..., 3) -> (..., 315)."""
    poses = _as_tensor(poses, "poses", "from_axis_angle")
    if poses.shape[-1] != NUM_JOINTS * 3:
        raise ValueError(f"frame.from_axis_angle: poses must be (..., 156), got {tuple(poses.shape)}")
    mats = rot.axis_angle_to_matrix(poses.reshape(poses.shape[:-1] + (NUM_JOINTS, 3)))  # (..., 156) -> (..., 52, 3)
    return pack(mats, _as_tensor(trans, "trans", "from_axis_angle"))


def to_axis_angle(frames: Tensor) -> tuple[Tensor, Tensor]:
    """(..., 315) -> AMASS poses (..., 156) axis-angle, trans (..., 3)."""
    mats, trans = unpack(frames)
    aa = rot.matrix_to_axis_angle(mats)  # (..., 52, 3)
    return aa.reshape(aa.shape[:-2] + (NUM_JOINTS * 3,)), trans


def identity_frames(shape: tuple[int, ...] = (), dtype: torch.dtype = torch.float32) -> Tensor:
    """Frames of the rest pose (all rotations identity, zero translation), shape + (315,)."""
    eye = torch.eye(3, dtype=dtype).expand(tuple(shape) + (NUM_JOINTS, 3, 3))
    return pack(eye, torch.zeros(tuple(shape) + (3,), dtype=dtype))
