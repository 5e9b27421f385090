"""Synthesized transitions by pose-matched splicing of two real clips, blended by inertialization.

For a pair (A, B) of single-label segments (world frames, 20 fps) that the data never joins:
1. Match: over the last frames of A (cut i) and the first frames of B (cut j), the cost of joining A[i]
   to B[j] is the squared distance of per-frame features in each frame's own facing frame (yaw
   removed, pelvis ground point at the origin): the feet and wrists relative to it, the pelvis height,
   and the feet velocities (so a walk joins in step: phase). The pair (i, j) with the lowest cost wins.
2. Align: B is rotated about the world up axis through its pelvis at j so its facing (ZYX yaw of the
   global orientation) equals A[i]'s, and shifted horizontally so its pelvis is over A[i]'s; heights
   stay (both clips stand on the ground).
3. Blend (inertialization, Bollo 2016): the offset between A and aligned B at the cut, per joint rotation
   (axis-angle of R_A R_B'^T) and for the translation, with its velocity v0 (minus the same offset one
   frame earlier), decays to zero over `blend` frames along the cubic Hermite curve with those end
   values, off(s) = (2s^3 - 3s^2 + 1) x0 + (s^3 - 2s^2 + s) blend v0, s = k / blend, 0 and flat at
   s = 1; frame k of the result is B'[j + k] with off(k) applied (k = 1..blend). So the output starts
   where A ends (position and velocity) and is B itself from k = blend on. (A critically damped spring,
   tried first, put the largest acceleration on the first blended frame: peak acceleration over the
   transition a median 4.7x the clips' own, 40x at p90, on 80 sampled splices; the cubic spreads it.)
Positions for the match come from the caller's `joints` function (FK of the body), frames (N, 315) ->
(N, J >= 22, 3).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import torch

from ..geometry import canonicalize as canon_mod
from ..geometry import frame as frame_mod
from ..geometry import rotations as rot

PELVIS, FEET, WRISTS = 0, (7, 8, 10, 11), (20, 21)
BLEND = 10         # frames of the inertialized in-between
SEARCH = 20        # frames of A's end and of B's start searched for the cut
VEL_WEIGHT = 0.1   # feet velocity (m per frame) weight beside positions (m)


@dataclass(frozen=True)
class Splice:
    cut_a: int       # index in A of its last frame used (S_p ends here)
    cut_b: int       # index in B of the frame matched to A[cut_a]
    cost: float      # the match cost (m^2)
    frames: np.ndarray  # (blend + len(B) - cut_b - 1 - blend, 315): the blended in-between, then aligned B


def features(frames: np.ndarray, joints: np.ndarray) -> np.ndarray:
    """World frames (N, 315) and their joint positions (N, J, 3) -> (N, K) match features."""
    yaw = rot.yaw_zyx(frame_mod.global_rotation(torch.from_numpy(frames.astype(np.float64)))).numpy()  # (N,)
    c, s = np.cos(-yaw), np.sin(-yaw)
    rel = joints[:, list(FEET) + list(WRISTS)] - joints[:, PELVIS:PELVIS + 1] * np.array([1.0, 1.0, 0.0])  # (N, 6, 3)
    x = c[:, None] * rel[..., 0] - s[:, None] * rel[..., 1]
    y = s[:, None] * rel[..., 0] + c[:, None] * rel[..., 1]
    local = np.stack((x, y, rel[..., 2]), -1)  # (N, 6, 3) in the frame's facing frame
    vel = np.gradient(local[:, :len(FEET)], axis=0) if len(frames) > 1 else np.zeros_like(local[:, :len(FEET)])
    return np.concatenate([local.reshape(len(frames), -1), joints[:, PELVIS, 2:3],
                           VEL_WEIGHT ** 0.5 * 10 * vel.reshape(len(frames), -1)], 1)


def best_cut(fa: np.ndarray, fb: np.ndarray, a_lo: int, b_hi: int) -> tuple[int, int, float]:
    """Feature rows of A (Na, K) and B (Nb, K): the (i >= a_lo, 1 <= j < b_hi) of least squared distance."""
    if a_lo >= len(fa) or b_hi <= 1:
        raise ValueError(f"splice.best_cut: empty search (a_lo {a_lo} of {len(fa)}, b_hi {b_hi})")
    d = ((fa[a_lo:, None, :] - fb[None, 1:b_hi, :]) ** 2).sum(-1)  # (Na - a_lo, b_hi - 1)
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    return a_lo + int(i), 1 + int(j), float(d[i, j])


def align(b_frames: np.ndarray, j: int, target: np.ndarray) -> np.ndarray:
    """Rotate B (N, 315) about the up axis through its pelvis at j to target's yaw; shift its pelvis xy
    onto target's (target: one frame (315,)); heights unchanged."""
    b = torch.from_numpy(b_frames.astype(np.float64))
    t = torch.from_numpy(target.astype(np.float64))
    yaw_t = rot.yaw_zyx(frame_mod.global_rotation(t))
    C = rot.rot_z(yaw_t) @ canon_mod.face_front_matrix(frame_mod.global_rotation(b[j]))  # (3, 3)
    origin = frame_mod.translation(b[j]).clone()
    origin[2] = 0.0
    out = canon_mod.apply(b, C, origin)
    shift = frame_mod.translation(t).clone()
    shift[2] = 0.0
    return frame_mod.with_global(out, frame_mod.global_rotation(out), frame_mod.translation(out) + shift).numpy()


def _log_offset(ra: torch.Tensor, rb: torch.Tensor) -> torch.Tensor:
    """Axis-angle of R_a R_b^T, (..., 52, 3, 3) -> (..., 52, 3)."""
    return rot.matrix_to_axis_angle(ra @ rb.transpose(-1, -2))


def decay(x0: np.ndarray, v0: np.ndarray, k: np.ndarray, blend: int = BLEND) -> np.ndarray:
    """The offset at frames k: cubic Hermite from (x0, v0 per frame) to (0, 0) at k = blend; (D,), (D,),
    (K,) -> (K, D), exactly 0 for k >= blend."""
    s = np.clip(k[:, None].astype(np.float64) / blend, 0.0, 1.0)
    return (2 * s ** 3 - 3 * s ** 2 + 1) * x0[None] + (s ** 3 - 2 * s ** 2 + s) * blend * v0[None]


def inertialize(a_frames: np.ndarray, b_aligned: np.ndarray, j: int, blend: int = BLEND) -> np.ndarray:
    """A (..., 315) ending at the cut frame, aligned B with B[j] matched to A[-1]: -> B[j+1:] with the
    decaying offset applied to its first `blend` frames (N - j - 1, 315)."""
    if len(a_frames) < 2 or j < 1 or j + 1 >= len(b_aligned):
        raise ValueError(f"splice.inertialize: need 2 frames of A and 1 <= j < len(B) - 1, got {len(a_frames)}, "
                         f"j = {j}, len(B) = {len(b_aligned)}")
    a = torch.from_numpy(a_frames[-2:].astype(np.float64))  # (2, 315): A[i-1], A[i]
    b = torch.from_numpy(b_aligned.astype(np.float64))
    ra, ta = frame_mod.unpack(a)  # (2, 52, 3, 3), (2, 3)
    rb, tb = frame_mod.unpack(b[j - 1:j + 1])
    o_prev, o_now = _log_offset(ra[0], rb[0]).numpy(), _log_offset(ra[1], rb[1]).numpy()  # (52, 3)
    x_prev, x_now = (ta[0] - tb[0]).numpy(), (ta[1] - tb[1]).numpy()
    x0 = np.concatenate([o_now.reshape(-1), x_now])  # (52*3 + 3,)
    v0 = x0 - np.concatenate([o_prev.reshape(-1), x_prev])
    rest = b[j + 1:]
    k = np.arange(1, len(rest) + 1)
    off = torch.from_numpy(decay(x0, v0, k, blend))  # (N', 159)
    r_rest, t_rest = frame_mod.unpack(rest)
    r_off = rot.axis_angle_to_matrix(off[:, :156].reshape(-1, 52, 3))  # (N', 159) -> (N', 52, 3)
    return frame_mod.pack(r_off @ r_rest, t_rest + off[:, 156:]).numpy()


def splice(a_frames: np.ndarray, b_frames: np.ndarray, joints: Callable[[np.ndarray], np.ndarray],
           min_prev: int, min_next: int, search: int = SEARCH, blend: int = BLEND) -> Splice:
    """Pose-matched splice of A then B (module docstring): A keeps at least min_prev frames up to its
    cut, B at least min_next + blend frames after its cut."""
    if len(a_frames) < min_prev + 1 or len(b_frames) < min_next + blend + 2:
        raise ValueError(f"splice.splice: A has {len(a_frames)} frames (need > {min_prev}), B {len(b_frames)} "
                         f"(need >= {min_next + blend + 2})")
    a_lo = max(min_prev, len(a_frames) - search)
    b_hi = min(search, len(b_frames) - min_next - blend - 1) + 1
    # features of the searched frames only, with one frame of margin for the velocity (np.gradient)
    a0, b1 = a_lo - 1, min(len(b_frames), b_hi + 1)
    fa = features(a_frames[a0:], joints(a_frames[a0:]))
    fb = features(b_frames[:b1], joints(b_frames[:b1]))
    i, j, cost = best_cut(fa, fb, 1, b_hi)
    i += a0
    b_al = align(b_frames, j, a_frames[i])
    return Splice(i, j, cost, inertialize(a_frames[:i + 1], b_al, j, blend).astype(np.float32))
