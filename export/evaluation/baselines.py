"""The baselines MultiAct is compared with (DESIGN §7): ACTOR + linear interpolation, without and
with aligning the second motion to the first.

- interpolate: the l_t transition frames between the last frame of S_p and the first of S_c: every
  rotation (global and the 51 joints) is slerped, the translation lerped, at t = i / (l_t + 1).
- align_to: rotate S_c about world Z and shift it horizontally so that its first frame's yaw (ZYX) and
  horizontal position equal those of S_p's last frame (heights stay as generated).
- actor_interp / interp_rollout: S_p and S_c (or every step of a long sequence) from ACTOR independently,
  S_c placed as generated (unaligned) or aligned, the transition interpolated.
"""

from __future__ import annotations

import numpy as np
import torch

from ..geometry import frame as frame_mod
from ..geometry import rotations as rot
from .rollout import LongMotion, StepSpan, actor_step


def _frame(x, name: str, fn: str) -> torch.Tensor:
    t = torch.as_tensor(np.asarray(x) if not torch.is_tensor(x) else x, dtype=torch.float64)
    if t.shape != (315,):
        raise ValueError(f"baselines.{fn}: {name} must be one (315,) frame, got shape {tuple(t.shape)}")
    return t


def interpolate(last: np.ndarray, first: np.ndarray, n: int) -> np.ndarray:
    """(n, 315) frames strictly between `last` and `first` (slerp rotations, lerp translation)."""
    if n < 0:
        raise ValueError(f"baselines.interpolate: transition length must be >= 0, got {n}")
    a, b = _frame(last, "last", "interpolate"), _frame(first, "first", "interpolate")
    if n == 0:
        return np.zeros((0, 315), np.float32)
    ra, ta = frame_mod.unpack(a)  # (52, 3, 3), (3,)
    rb, tb = frame_mod.unpack(b)
    qa, qb = rot.matrix_to_quaternion(ra), rot.matrix_to_quaternion(rb)  # (52, 4)
    t = torch.arange(1, n + 1, dtype=torch.float64) / (n + 1)  # (n,)
    q = rot.quaternion_slerp(qa[None], qb[None], t[:, None])  # (n, 52, 4)
    x = ta[None] + t[:, None] * (tb - ta)[None]  # (n, 3)
    return frame_mod.pack(rot.quaternion_to_matrix(q), x).numpy().astype(np.float32)


def align_to(prev_last: np.ndarray, motion: np.ndarray) -> np.ndarray:
    """motion (L, 315) turned about Z and shifted in x/y so that its first frame matches the yaw and
    horizontal position of prev_last (315,)."""
    p = _frame(prev_last, "prev_last", "align_to")
    m = torch.as_tensor(np.asarray(motion), dtype=torch.float64)
    if m.ndim != 2 or m.shape[1] != 315 or m.shape[0] < 1:
        raise ValueError(f"baselines.align_to: motion must be (L>=1, 315), got shape {tuple(m.shape)}")
    yaw_p = rot.yaw_zyx(frame_mod.global_rotation(p))
    yaw_m = rot.yaw_zyx(frame_mod.global_rotation(m[0]))
    q = rot.rot_z(yaw_p - yaw_m)  # (3, 3)
    x = frame_mod.translation(m)  # (L, 3)
    src, dst = frame_mod.translation(m[0]).clone(), frame_mod.translation(p).clone()
    src[2] = 0.0
    dst[2] = 0.0
    x_new = (x - src) @ q.T + dst
    return frame_mod.with_global(m, q @ frame_mod.global_rotation(m), x_new).numpy().astype(np.float32)


def join(prev: np.ndarray, nxt: np.ndarray, trans_len: int, aligned: bool) -> tuple[np.ndarray, np.ndarray]:
    """(transition (trans_len, 315), placed next motion) between prev (L_p, 315) and nxt (L_c, 315)."""
    placed = align_to(prev[-1], nxt) if aligned else np.asarray(nxt, np.float32)
    return interpolate(prev[-1], placed[0], trans_len), placed


def actor_interp(actor, prev_action, action, prev_len, trans_len, curr_len, style, generator: torch.Generator,
                 aligned: bool) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """For B (a_p, a_c, l_p, l_t, l_c): ACTOR S_p and S_c, interpolated transition.
    Returns B triples (S_p (l_p, 315), T (l_t, 315), S_c (l_c, 315))."""
    sp = actor_step(actor, prev_action, prev_len, style, generator)
    sc = actor_step(actor, action, curr_len, style, generator)
    tl = np.asarray(trans_len, np.int64).reshape(-1)
    if tl.size == 1:
        tl = np.repeat(tl, len(sp))
    if tl.shape != (len(sp),):
        raise ValueError(f"baselines.actor_interp: trans_len must have {len(sp)} entries, got {tl.shape}")
    out = []
    for p, c, n in zip(sp, sc, tl):
        t, placed = join(p, c, int(n), aligned)
        out.append((p, t, placed))
    return out


def interp_rollout(actor, labels: np.ndarray, trans_len: np.ndarray, action_len: np.ndarray,
                   generator: torch.Generator, aligned: bool, style=0) -> list[LongMotion]:
    """Long-term baseline: every step's action from ACTOR, joined by interpolated transitions."""
    labels = np.asarray(labels, dtype=np.int64)
    if labels.ndim != 2 or labels.shape[1] < 1:
        raise ValueError(f"baselines.interp_rollout: labels must be (B, S>=1), got shape {labels.shape}")
    trans_len, action_len = np.asarray(trans_len, np.int64), np.asarray(action_len, np.int64)
    b, s = labels.shape
    steps = [actor_step(actor, labels[:, k], action_len[labels[:, k]], style, generator) for k in range(s)]
    out = []
    for i in range(b):
        parts = [steps[0][i]]
        spans = [StepSpan(int(labels[i, 0]), 0, 0, len(steps[0][i]))]
        for k in range(1, s):
            t, placed = join(parts[-1], steps[k][i], int(trans_len[labels[i, k]]), aligned)
            start = spans[-1].end
            parts += [t, placed]
            spans.append(StepSpan(int(labels[i, k]), start, start + len(t), start + len(t) + len(placed)))
        out.append(LongMotion(np.concatenate(parts).astype(np.float32), spans))
    return out
