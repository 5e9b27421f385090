"""Foot height, penetration and skate on constructed motion (issue #14)."""

import numpy as np
import pytest

from export.evaluation import foot_metrics

FPS = 20.0


def _body(n: int) -> np.ndarray:
    j = np.zeros((n, 22, 3))
    j[:, :, 2] = 1.0  # everything 1 m up but the feet
    for k, x in zip(foot_metrics.FOOT_JOINTS, (-0.1, 0.1, -0.1, 0.1)):
        j[:, k] = [x, 0.0, 0.0]
    return j


def test_a_foot_sliding_at_10_cm_s_in_contact_is_a_10_cm_s_skate():
    j = _body(40)
    j[:, list(foot_metrics.FOOT_JOINTS), 1] += 0.10 * np.arange(40)[:, None] / FPS
    s, n = foot_metrics.skate(j, FPS)
    assert n == 39 * 4 and s / n == pytest.approx(0.10)
    assert foot_metrics.skate_of([j, _body(30)], FPS) == pytest.approx(0.10 * 156 / (156 + 29 * 4))


def test_swing_frames_are_not_contacts_and_planted_feet_do_not_skate():
    j = _body(40)
    j[20:, 7, 2] += 0.2  # the left ankle lifts 20 cm: above the contact height
    j[20:, 7, 0] += np.arange(20) * 0.08  # and moves fast while up
    s, n = foot_metrics.skate(j, FPS)
    assert s == pytest.approx(0.0, abs=1e-12) and n < 39 * 4


def test_height_and_penetration_of_a_sinking_body():
    j = _body(10)
    j[..., 2] -= 0.047  # the whole body 4.7 cm below the ground
    h, p = foot_metrics.height_and_penetration(j)
    assert h == pytest.approx(-0.047) and p == pytest.approx(0.047)
    with pytest.raises(ValueError, match="foot_metrics.skate"):
        foot_metrics.skate(np.zeros((5, 8, 3)), FPS)
