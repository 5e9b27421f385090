"""FlowMDM Peak Jerk / Area Under Jerk on constructed motion (issue #14)."""

import numpy as np
import pytest

from export.evaluation import smoothness

FPS = 20.0


def test_uniform_motion_has_no_jerk_and_a_step_peaks_at_twice_its_size():
    t = np.arange(30)[:, None, None] / FPS
    walk = np.zeros((30, 4, 3)) + t * np.array([1.0, 0.0, 0.0])
    assert np.allclose(smoothness.jerk_frames(walk, FPS), 0.0)
    pop = walk.copy()
    pop[15:, 2] += np.array([0.03, 0.04, 0.0])  # one joint pops 3 cm in x, 4 cm in y
    c = smoothness.seam_curve(pop, 15, FPS)
    # third difference of a step d: d, -2d, d on the stencils starting at s-3, s-2, s-1; L1 over xyz
    assert c[:3] == pytest.approx(np.array([0.07, 0.14, 0.07]) * FPS ** 3)
    pj, auj = smoothness.peak_and_auj(c[None], 0.0, FPS)
    assert pj == pytest.approx(0.14 * FPS ** 3)
    assert auj == pytest.approx(0.28 * FPS ** 3 / FPS)


def test_junction_stencils_are_kept_apart():
    t = np.arange(40)[:, None, None] / FPS
    m = np.zeros((40, 3, 3)) + t * np.array([0.5, 0.0, 0.0])
    m[20:] += 0.1  # clip junction at 20
    inside, cross = smoothness.in_clip_jerk(m, FPS, [20])
    assert np.allclose(inside, 0.0) and len(cross) == 3 and cross.max() > 0


def test_real_vs_real_auj_is_near_zero_against_its_own_mean():
    rng = np.random.default_rng(0)
    curves = rng.normal(100.0, 5.0, size=(400, smoothness.WINDOW))
    pj, auj = smoothness.peak_and_auj(curves, 100.0, FPS)
    assert abs(pj - 100.0) < 3.0 and auj < 0.5
    _, auj_pop = smoothness.peak_and_auj(curves + 50.0, 100.0, FPS)
    assert auj_pop == pytest.approx(50.0 * smoothness.WINDOW / FPS, rel=0.05)
