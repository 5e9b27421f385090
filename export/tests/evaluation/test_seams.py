"""Seam metrics on constructed motion whose answers are known (issue #14)."""

import numpy as np
import pytest

from export.evaluation import seams

FPS = 20.0


def _walk(n: int, speed: float, joints: int = 5) -> np.ndarray:
    """(n, J, 3): every joint moves along x at `speed` m/s."""
    t = np.arange(n)[:, None, None] / FPS
    base = np.random.default_rng(0).normal(0, 0.3, (1, joints, 3))
    return base + t * np.array([speed, 0.0, 0.0])


def _reference(speed: float = 0.3) -> seams.InClipReference:
    real = [_walk(200, s) for s in np.linspace(0.0, 2 * speed, 9)]
    return seams.InClipReference.build([seams.in_clip_stencils(r, (), FPS) for r in real])


def test_a_5cm_pop_is_a_5cm_jump_and_no_velocity_mismatch():
    m = np.zeros((30, 5, 3))
    m[12:] += np.array([0.05, 0.0, 0.0])  # every joint pops 5 cm between frames 11 and 12
    v = seams.seam_values(m, 12, FPS)
    assert v["jump_cm"] == pytest.approx(5.0)
    assert v["jump_max_cm"] == pytest.approx(5.0)
    assert v["velocity_mismatch"] == pytest.approx(0.0)  # static on both sides: the jump alone sees it


def test_real_continuation_matches_its_reference_and_a_frozen_segment_gives_zero():
    ref = _reference()
    real = _walk(40, 0.3)
    t = seams.seam_table([real] * 3, [10, 15, 20], FPS)
    s = seams.summarize(t, ref)
    assert s["jump_cm"] == pytest.approx(0.3 / FPS * 100)
    assert s["jump_ratio"] == pytest.approx(1.0, abs=0.05)
    assert s["freeze_ratio"] == pytest.approx(1.0, abs=0.05)
    frozen = real.copy()
    frozen[10:] = frozen[9]  # the motion stops at the seam: no jump, then nothing moves
    s = seams.summarize(seams.seam_table([frozen], [10], FPS), ref)
    assert s["jump_cm"] == 0.0 and s["freeze_ratio"] == 0.0
    assert s["velocity_mismatch"] == pytest.approx(0.3, rel=1e-6)  # it was moving at 0.3 m/s


def test_in_clip_stencils_skip_junctions_and_the_reference_matches_speed():
    m = _walk(60, 0.5)
    m[30:] += 0.2  # a clip junction at frame 30 (a 20 cm gap)
    inside = seams.in_clip_stencils(m, [30], FPS)
    assert inside["jump_cm"].max() == pytest.approx(0.5 / FPS * 100)  # the gap never counts
    ref = _reference()
    slow, fast = ref.expected("jump_cm", np.array([0.0, 0.6]))
    assert slow < 0.5 < fast  # matched at speed: 0 m/s -> ~0 cm, 0.6 m/s -> ~3 cm
    with pytest.raises(ValueError, match="seams.seam_values: seam 1"):
        seams.seam_values(m, 1, FPS)
