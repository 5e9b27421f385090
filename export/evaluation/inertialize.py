"""Two transition baselines a learned transition has to beat (issue #14): hold-last-frame and the
games industry's inertialized blend.

Both continue from a previous motion `prev` (L_p >= 2, 315) into a target motion `target` (the next
action as some generator made it, already placed: baselines.align_to), frames as DESIGN §1.

- hold(prev, n): the n transition frames are copies of prev's last frame (the motion freezes, then the
  target starts where it is: a pop at the end of the hold).
- inertialize(prev, target, n): the output switches to the target at once and carries the offset
  between the two, decaying critically damped so that it is below DECAY_LEFT of its start after the n
  transition frames. With target frame 0 at the time of prev's last frame, output frame k (k >= 1) =
  offset(k) applied to target[k], offset(k) = (x0 + (v0 + w x0) k) exp(-w k), where x0 is prev[-1] minus
  target[0] and v0 is prev's last velocity minus target's first (per frame); so the output keeps prev's
  last position AND velocity at the seam. Rotations (global and the 51 joints) carry their offsets as
  rotation vectors, R_out = exp(x(k)) R_target; translation as a vector. The target needs n_out + 1
  frames for n_out output frames.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from ..geometry import frame as frame_mod
from ..geometry import rotations as rot

DECAY_LEFT = 0.01  # offset left after the transition, relative to its start
MIN_DECAY_FRAMES = 4  # transitions shorter than this decay over this many frames


def _frames(x, name: str, fn: str, min_len: int) -> torch.Tensor:
    t = torch.as_tensor(np.asarray(x), dtype=torch.float64)
    if t.ndim != 2 or t.shape[1] != 315 or t.shape[0] < min_len:
        raise ValueError(f"inertialize.{fn}: {name} must be ({min_len}+, 315) frames, got shape {tuple(t.shape)}")
    return t


def hold(prev: np.ndarray, n: int) -> np.ndarray:
    """(n, 315): prev's last frame, n times."""
    p = _frames(prev, "prev", "hold", 1)
    if n < 0:
        raise ValueError(f"inertialize.hold: transition length must be >= 0, got {n}")
    return p[-1:].repeat(n, 1).numpy().astype(np.float32)


def decay_rate(n: int) -> float:
    """w (per frame) with (1 + w L) exp(-w L) = DECAY_LEFT for L = max(n, MIN_DECAY_FRAMES)."""
    length = max(int(n), MIN_DECAY_FRAMES)
    lo, hi = 1e-3, 50.0  # bisection on u = w L: (1 + u) exp(-u) falls monotonically
    for _ in range(60):
        mid = (lo + hi) / 2
        if (1 + mid) * math.exp(-mid) > DECAY_LEFT:
            lo = mid
        else:
            hi = mid
    return hi / length


def inertialize(prev: np.ndarray, target: np.ndarray, n: int) -> np.ndarray:
    """(len(target) - 1, 315) output frames after prev (module docstring); n = transition length that
    sets the decay."""
    p = _frames(prev, "prev", "inertialize", 2)
    t = _frames(target, "target", "inertialize", 2)
    w = decay_rate(n)
    rp, xp = frame_mod.unpack(p[-2:])  # (2, 52, 3, 3), (2, 3)
    rt, xt = frame_mod.unpack(t)  # (M, 52, 3, 3), (M, 3)
    # rotation offsets as rotation vectors (52, 3): where prev ends relative to the target's frame 0,
    # and the difference of their per-frame angular velocities
    x0_r = rot.matrix_to_axis_angle(rp[1] @ rt[0].transpose(-1, -2))
    v0_r = (rot.matrix_to_axis_angle(rp[1] @ rp[0].transpose(-1, -2))
            - rot.matrix_to_axis_angle(rt[1] @ rt[0].transpose(-1, -2)))
    x0_x, v0_x = xp[1] - xt[0], (xp[1] - xp[0]) - (xt[1] - xt[0])  # (3,)
    k = torch.arange(1, t.shape[0], dtype=torch.float64)  # (M-1,) output frame k follows target[k]
    decay = torch.exp(-w * k)
    off_r = (x0_r[None] + (v0_r + w * x0_r)[None] * k[:, None, None]) * decay[:, None, None]  # (M-1, 52, 3)
    off_x = (x0_x[None] + (v0_x + w * x0_x)[None] * k[:, None]) * decay[:, None]  # (M-1, 3)
    r_out = rot.axis_angle_to_matrix(off_r) @ rt[1:]
    return frame_mod.pack(r_out, xt[1:] + off_x).numpy().astype(np.float32)
