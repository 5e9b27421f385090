"""Hold and inertialized blend on constructed motion (issue #14)."""

import numpy as np
import pytest
import torch

from export.evaluation import inertialize as inert
from export.geometry import frame as frame_mod


def _line(n: int, v=(0.02, 0.0, 0.0), start=(0.0, 0.0, 0.9)) -> np.ndarray:
    """Identity rotations, translation moving v per frame."""
    x = torch.tensor(start, dtype=torch.float64) + torch.arange(n, dtype=torch.float64)[:, None] * torch.tensor(v)
    r = torch.eye(3, dtype=torch.float64).expand(n, 52, 3, 3)
    return frame_mod.pack(r, x).numpy()


def test_hold_repeats_the_last_frame():
    prev = _line(10)
    h = inert.hold(prev, 6)
    assert h.shape == (6, 315) and np.allclose(h, prev[-1])


def test_an_exact_continuation_is_left_alone():
    full = _line(40)
    out = inert.inertialize(full[:10], full[9:], 10)
    assert np.allclose(out, full[10:], atol=1e-6)


def test_an_offset_decays_and_the_seam_keeps_position_and_velocity():
    prev = _line(10)
    target = _line(31, start=(0.5, 0.3, 0.8))  # 58 cm away, same velocity
    out = inert.inertialize(prev, target, 10)
    x = out[:, 312:315]
    # first output frame continues prev's velocity (to first order in the decay)
    step0 = x[0] - prev[-1, 312:315]
    assert np.linalg.norm(step0 - (prev[-1, 312:315] - prev[-2, 312:315])) < 0.2 * np.linalg.norm(x[0] - target[1, 312:315])
    left = np.linalg.norm(x[9] - target[10, 312:315]) / np.linalg.norm(prev[-1, 312:315] - target[0, 312:315])
    assert left == pytest.approx(inert.DECAY_LEFT, rel=1e-3)
    assert inert.decay_rate(2) == pytest.approx(inert.decay_rate(inert.MIN_DECAY_FRAMES))
    with pytest.raises(ValueError, match="inertialize.inertialize: target"):
        inert.inertialize(prev, target[:1], 10)
