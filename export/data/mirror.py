"""Left-right mirrored copies of motion: reflect the world across x = 0 and swap left/right joints.

With M = diag(-1, 1, 1) (the body frame's lateral axis is x, and we reflect the world's x):
  R0' = M R0 M,  R_j' = M R_{m(j)} M (m = skeleton.MIRROR),  x' = M (J0 + x) - J0.
By induction G_j' = M G_{m(j)} M, so for a left-right symmetric rest skeleton (M J_j = J_{m(j)})
the mirrored joint positions are p_j' = M p_{m(j)}: the reflected motion, left and right swapped.
Lateral action labels swap too (LATERAL_LABELS).
"""

from __future__ import annotations

import numpy as np

from ..geometry import frame as frame_mod
from ..geometry.skeleton import MIRROR, NUM_JOINTS

M = np.diag([-1.0, 1.0, 1.0])

_PAIRS = [
    ("wave-left-hand", "wave-right-hand"),
    ("raise-up-left-hand", "raise-up-right-hand"),
    ("walk-left", "walk-right"),
    ("walk-turn-left", "walk-turn-right"),
]
LATERAL_LABELS: dict[str, str] = {a: b for a, b in _PAIRS} | {b: a for a, b in _PAIRS}


def mirror_label(label: str) -> str:
    return LATERAL_LABELS.get(label, label)


def mirror_rotations(rots: np.ndarray, trans: np.ndarray, pelvis_rest: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (..., 52, 3, 3) (0 = global, 1.. local) and translation (..., 3) -> mirrored copies."""
    if rots.shape[-3:] != (NUM_JOINTS, 3, 3):
        raise ValueError(f"mirror: rotations must be (..., 52, 3, 3), got {rots.shape}")
    if trans.shape[-1] != 3 or trans.shape[:-1] != rots.shape[:-3]:
        raise ValueError(f"mirror: translation must be {rots.shape[:-3] + (3,)}, got {trans.shape}")
    j0 = np.zeros(3) if pelvis_rest is None else np.asarray(pelvis_rest, dtype=np.float64)
    out = M @ rots[..., MIRROR, :, :] @ M  # MIRROR[0] = 0: the global orientation maps to M R0 M
    return out, (trans + j0) @ M.T - j0


def mirror_frames(frames: np.ndarray) -> np.ndarray:
    """315-d frames (..., 315) -> mirrored frames (same dtype); our rest pelvis is the origin."""
    if frames.shape[-1] != frame_mod.FRAME_DIM:
        raise ValueError(f"mirror: frames must be (..., 315), got {frames.shape}")
    rots, trans = frame_mod.unpack(np.asarray(frames, dtype=np.float64))
    r2, t2 = mirror_rotations(rots.numpy() if hasattr(rots, "numpy") else rots,
                              trans.numpy() if hasattr(trans, "numpy") else trans)
    out = frame_mod.pack(np.ascontiguousarray(r2), np.ascontiguousarray(t2))
    out = out.numpy() if hasattr(out, "numpy") else out
    return out.astype(frames.dtype)
