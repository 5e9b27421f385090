"""Frame-rate conversion of skeletal motion: slerp for rotations, linear for translations.

Output frame k sits at time k / fps_out; it interpolates the two input frames around
t = k * fps_in / fps_out (in input frames). 30 -> 20 fps takes input frames 0, 1.5, 3, 4.5, ...
"""

from __future__ import annotations

import numpy as np

from ..geometry import rotations as rot


def sample_times(num_frames: int, fps_in: float, fps_out: float) -> np.ndarray:
    """Fractional input-frame indices (K,) of the output frames that lie inside the input clip."""
    if num_frames < 1:
        raise ValueError(f"resample: need at least one input frame, got {num_frames}")
    if not (fps_in > 0 and fps_out > 0):
        raise ValueError(f"resample: fps must be positive, got fps_in={fps_in} fps_out={fps_out}")
    step = fps_in / fps_out
    count = int(np.floor((num_frames - 1) / step + 1e-9)) + 1
    return np.arange(count) * step


def _brackets(times: np.ndarray, num_frames: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    i0 = np.clip(np.floor(times + 1e-9).astype(np.int64), 0, num_frames - 1)
    i1 = np.minimum(i0 + 1, num_frames - 1)
    w = np.clip(times - i0, 0.0, 1.0)
    return i0, i1, w


def resample_linear(x: np.ndarray, times: np.ndarray) -> np.ndarray:
    """x (F, ...) sampled at fractional frame indices times (K,) -> (K, ...)."""
    i0, i1, w = _brackets(times, x.shape[0])
    w = w.reshape((-1,) + (1,) * (x.ndim - 1))
    return x[i0] * (1.0 - w) + x[i1] * w


def resample_rotations(mats: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Rotation matrices (F, ..., 3, 3) -> (K, ..., 3, 3) by quaternion slerp between neighbours."""
    if mats.shape[-2:] != (3, 3):
        raise ValueError(f"resample: rotations must end in (3, 3), got {mats.shape}")
    i0, i1, w = _brackets(times, mats.shape[0])
    q = rot.matrix_to_quaternion(np.ascontiguousarray(mats, dtype=np.float64))  # (F, ..., 4)
    w = np.broadcast_to(w.reshape((-1,) + (1,) * (q.ndim - 2)), (len(times),) + q.shape[1:-1])
    out = rot.quaternion_slerp(q[i0], q[i1], np.array(w))  # (K, ..., 4)
    return rot.quaternion_to_matrix(out)


def resample_motion(
    trans: np.ndarray, rots: np.ndarray, fps_in: float, fps_out: float
) -> tuple[np.ndarray, np.ndarray]:
    """Local translations (F, J, 3) and rotations (F, J, 3, 3) from fps_in to fps_out."""
    if trans.shape[0] != rots.shape[0]:
        raise ValueError(f"resample: {trans.shape[0]} translation frames vs {rots.shape[0]} rotation frames")
    times = sample_times(trans.shape[0], fps_in, fps_out)
    return resample_linear(trans, times), resample_rotations(rots, times)


def resample_axis_angle(aa: np.ndarray, trans: np.ndarray, fps_in: float, fps_out: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Axis-angle rotations (F, J, 3) and translations (F, 3) -> (K, J, 3, 3) matrices and (K, 3)
    at fps_out, by the same slerp / linear rule; only the input frames next to an output frame are
    converted (a 120 fps AMASS file reads one frame in six)."""
    if aa.shape[0] != trans.shape[0] or aa.shape[-1] != 3:
        raise ValueError(f"resample: axis-angle {aa.shape} and translation {trans.shape} frames must match")
    times = sample_times(aa.shape[0], fps_in, fps_out)
    i0, i1, w = _brackets(times, aa.shape[0])
    need, inv = np.unique(np.concatenate((i0, i1)), return_inverse=True)
    q = rot.axis_angle_to_quaternion(np.ascontiguousarray(aa[need], dtype=np.float64))  # (U, J, 4)
    q0, q1 = q[inv[:len(i0)]], q[inv[len(i0):]]
    ww = np.broadcast_to(w.reshape((-1,) + (1,) * (q.ndim - 2)), (len(times),) + q.shape[1:-1])
    return rot.quaternion_to_matrix(rot.quaternion_slerp(q0, q1, np.array(ww))), resample_linear(trans, times)
