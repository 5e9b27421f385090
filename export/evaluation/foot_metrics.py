"""Ground and feet (issue #14): lowest-foot height, penetration and foot skate, on body joints (Z up).

- Foot joints: left/right ankle and left/right foot (ball): 7, 8, 10, 11 (DESIGN §2).
- Height / penetration (per motion): mean over frames of the lowest foot joint's z above / below z = 0.
- Contact (as reports/corpus.md's "planted"): a foot joint is in contact over the frame step t -> t+1
  when its z at t is within CONTACT_HEIGHT of its own lowest z in the motion, and its 3-D speed over the
  step is below CONTACT_SPEED. The level is the motion's own, so a body that sank or floats still has
  contacts; how far it sank is the height metric's job. A foot sliding at 10 cm/s is a contact (10 cm/s
  is below CONTACT_SPEED) and its slide counts.
- Skate (m/s): mean horizontal (x, y) speed over the contact steps of all foot joints. The ratio to real
  is skate of a sample / skate of real test motion measured the same way.
"""

from __future__ import annotations

import numpy as np

FOOT_JOINTS = (7, 8, 10, 11)
CONTACT_HEIGHT = 0.03  # m above the joint's lowest level in the motion
CONTACT_SPEED = 0.5  # m/s, 3-D speed over the frame step


def _joints(joints: np.ndarray, fn: str) -> np.ndarray:
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3 or p.shape[1] <= max(FOOT_JOINTS):
        raise ValueError(f"foot_metrics.{fn}: expected joints (T, J>{max(FOOT_JOINTS)}, 3), got shape {p.shape}")
    return p


def height_and_penetration(joints: np.ndarray, ground: float = 0.0) -> tuple[float, float]:
    """(mean lowest-foot height above `ground`, mean depth below it) of one motion (T, J, 3), m."""
    p = _joints(joints, "height_and_penetration")
    low = p[:, list(FOOT_JOINTS), 2].min(axis=1) - ground  # (T,)
    return float(low.mean()), float(np.maximum(-low, 0.0).mean())


def skate(joints: np.ndarray, fps: float) -> tuple[float, int]:
    """(summed horizontal speed over contact steps in m/s, number of contact steps) of one motion;
    the skate of several motions is sum of sums / sum of counts (`skate_of`)."""
    p = _joints(joints, "skate")
    if p.shape[0] < 2:
        return 0.0, 0
    f = p[:, list(FOOT_JOINTS)]  # (T, 4, 3)
    level = f[:, :, 2].min(axis=0)  # (4,)
    step = np.diff(f, axis=0) * fps  # (T-1, 4, 3) velocity over t -> t+1
    contact = (f[:-1, :, 2] - level[None] < CONTACT_HEIGHT) & (np.linalg.norm(step, axis=-1) < CONTACT_SPEED)
    horiz = np.linalg.norm(step[..., :2], axis=-1)  # (T-1, 4)
    return float(horiz[contact].sum()), int(contact.sum())


def skate_of(motions: list[np.ndarray], fps: float) -> float:
    """Mean horizontal foot speed over all contact steps of a list of motions (m/s); NaN without contacts."""
    s, n = 0.0, 0
    for m in motions:
        a, b = skate(m, fps)
        s, n = s + a, n + b
    return s / n if n else float("nan")
