"""Transition smoothness as FlowMDM defines it (Barquero et al., CVPR 2024): Peak Jerk and Area Under
Jerk, on body joint positions (issue #14).

- Jerk of a frame stencil k (frames k .. k+3): the third finite difference of every joint's position,
  its L1 norm over x, y, z, then the MAXIMUM over joints (FlowMDM's `calculate_jerk`); we scale it by
  fps^3 to m/s^3 (FlowMDM reports raw per-frame differences; the factor is a constant).
- Curves are aligned at the seam s (the first generated frame): entries s-3 .. s+WINDOW-4, so the first
  entry is the stencil s-3..s (three S_p frames and the first generated one) and the window covers the
  seam and the transition. The curve of a sample is the mean over its motions of these entries.
- Peak Jerk (PJ): the maximum of the mean curve. Area Under Jerk (AUJ): sum over the window of
  |mean curve - real mean jerk| / fps (m/s^2), where the real mean jerk is the mean of the jerk of every
  in-clip stencil of real motion (`in_clip_jerk`: stencils containing a clip junction are left out of it
  and reported apart by the harness).
"""

from __future__ import annotations

import numpy as np

WINDOW = 13  # entries: 3 before the seam + the seam stencil + 9 more (a 10-frame transition)
BEFORE = 3


def jerk_frames(joints: np.ndarray, fps: float) -> np.ndarray:
    """(T, J, 3) metres -> (T-3,) max over joints of the L1 norm of the third difference, m/s^3."""
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3 or p.shape[0] < 4:
        raise ValueError(f"smoothness.jerk_frames: expected (T>=4, J, 3) joints, got shape {p.shape}")
    d3 = p[3:] - 3.0 * p[2:-1] + 3.0 * p[1:-2] - p[:-3]  # (T-3, J, 3)
    return np.abs(d3).sum(-1).max(-1) * fps ** 3


def seam_curve(joints: np.ndarray, seam: int, fps: float, window: int = WINDOW) -> np.ndarray:
    """(window,) jerk entries seam-3 .. seam-3+window-1 of one motion; NaN where the motion ends."""
    c = jerk_frames(joints, fps)
    out = np.full(window, np.nan)
    lo = seam - BEFORE
    if lo < 0:
        raise ValueError(f"smoothness.seam_curve: seam {seam} needs {BEFORE} frames before it")
    n = max(0, min(window, len(c) - lo))
    out[:n] = c[lo:lo + n]
    return out


def in_clip_jerk(joints: np.ndarray, fps: float, junctions=()) -> tuple[np.ndarray, np.ndarray]:
    """(in-clip stencil jerks, junction stencil jerks) of one real sequence (T, J, 3); a junction frame j
    means frames j-1 and j belong to different clips, so stencils k with k < j <= k+3 cross it."""
    c = jerk_frames(joints, fps)
    cross = np.zeros(len(c), bool)
    for j in junctions:
        cross[max(0, int(j) - 3):max(0, min(len(c), int(j)))] = True
    return c[~cross], c[cross]


def peak_and_auj(curves: np.ndarray, real_mean: float, fps: float) -> tuple[float, float]:
    """(PJ, AUJ) of a sample's curves (N, window): PJ = max of the mean curve, AUJ = sum |mean - real| / fps."""
    c = np.asarray(curves, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] < 1:
        raise ValueError(f"smoothness.peak_and_auj: expected curves (N>=1, W), got shape {c.shape}")
    mean = np.nanmean(c, axis=0)
    mean = mean[np.isfinite(mean)]
    if mean.size == 0:
        raise ValueError("smoothness.peak_and_auj: every curve entry is NaN")
    return float(mean.max()), float(np.abs(mean - real_mean).sum() / fps)
