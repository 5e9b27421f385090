import numpy as np
import pytest

from export.evaluation import metrics


def test_fid_of_identical_gaussians_is_near_zero():
    rng = np.random.default_rng(0)
    cov = np.diag([1.0, 2.0, 0.5, 1.5])
    a = rng.multivariate_normal(np.zeros(4), cov, size=20000)
    b = rng.multivariate_normal(np.zeros(4), cov, size=20000)
    assert metrics.fid(a, b) < 0.01
    assert metrics.fid(a, a) == pytest.approx(0.0, abs=1e-8)


def test_fid_of_shifted_means_matches_closed_form():
    rng = np.random.default_rng(1)
    a = rng.standard_normal((20000, 3))
    shift = np.array([1.0, -2.0, 0.5])
    # same samples shifted: covariances identical, so FID = |shift|^2 exactly
    assert metrics.fid(a, a + shift) == pytest.approx(float(shift @ shift), rel=1e-6)


def test_frechet_distance_closed_form_for_scaled_covariance():
    # N(0, I) vs N(m, s^2 I) in d dims: |m|^2 + d (1 - s)^2
    d, s = 5, 3.0
    m = np.arange(d, dtype=float)
    value = metrics.frechet_distance(np.zeros(d), np.eye(d), m, s * s * np.eye(d))
    assert value == pytest.approx(float(m @ m) + d * (1 - s) ** 2, rel=1e-9)


def test_fid_rejects_mismatched_features():
    with pytest.raises(ValueError, match="metrics.fid"):
        metrics.fid(np.zeros((10, 3)), np.zeros((10, 4)))
    with pytest.raises(ValueError, match="NaN"):
        metrics.fid(np.full((10, 3), np.nan), np.zeros((10, 3)))


def test_topk_accuracy():
    logits = np.array([[3.0, 2.0, 1.0], [1.0, 3.0, 2.0], [1.0, 2.0, 3.0], [3.0, 1.0, 2.0]])
    labels = np.array([0, 2, 0, 1])
    assert metrics.topk_accuracy(logits, labels, 1) == pytest.approx(0.25)
    assert metrics.topk_accuracy(logits, labels, 2) == pytest.approx(0.5)
    assert metrics.topk_accuracy(logits, labels, 3) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="k=4"):
        metrics.topk_accuracy(logits, labels, 4)
    with pytest.raises(ValueError, match="label outside"):
        metrics.topk_accuracy(logits, np.array([0, 1, 2, 3]), 1)


def test_diversity_of_gaussian_matches_expected_distance():
    # For x, y ~ N(0, I_d) independent, E|x - y| = 2 Gamma((d+1)/2) / Gamma(d/2); d = 2 -> sqrt(pi)
    rng = np.random.default_rng(2)
    f = rng.standard_normal((5000, 2))
    vals = [metrics.diversity(f, rng) for _ in range(50)]
    assert np.mean(vals) == pytest.approx(np.sqrt(np.pi), rel=0.03)


def test_multimodality_is_within_label_spread():
    rng = np.random.default_rng(3)
    centres = np.array([[0.0, 0.0], [100.0, 0.0], [0.0, 100.0]])
    labels = np.repeat(np.arange(3), 200)
    f = centres[labels] + 0.01 * rng.standard_normal((600, 2))
    mm = metrics.multimodality(f, labels, rng)
    div = metrics.diversity(f, rng)
    assert mm < 0.05  # pairs never cross labels
    assert div > 30.0  # random pairs mostly do
    with pytest.raises(ValueError, match="no label"):
        metrics.multimodality(f[:3], np.array([0, 1, 2]), rng)


def test_mean_interval_covers_the_mean():
    rng = np.random.default_rng(4)
    covered = 0
    for _ in range(400):
        v = rng.normal(5.0, 2.0, size=20)
        m, lo, hi = metrics.mean_interval(v)
        assert lo <= m <= hi
        covered += lo <= 5.0 <= hi
    assert 0.91 <= covered / 400 <= 0.99  # nominal 95%
    assert metrics.mean_interval([2.0, 2.0, 2.0]) == [2.0, 2.0, 2.0]
    with pytest.raises(ValueError, match="at least 2"):
        metrics.mean_interval([1.0])


def test_jerk_of_cubic_polynomial_is_constant():
    fps = 20.0
    t = np.arange(30) / fps
    c = np.array([0.7, -0.2, 1.3])  # per-axis cubic coefficient
    pos = t[:, None] ** 3 * c + 0.5 * t[:, None] ** 2 - t[:, None]  # (T, 3)
    joints = np.stack([pos, pos + 1.0], axis=1)  # (T, 2, 3)
    curve = metrics.jerk_curve(joints, fps)
    assert curve.shape == (27,)
    np.testing.assert_allclose(curve, 6.0 * np.linalg.norm(c), rtol=1e-6)
    # a linear motion has no jerk
    lin = np.stack([t, 2 * t, 0 * t], axis=1)[:, None, :]
    np.testing.assert_allclose(metrics.jerk_curve(lin, fps), 0.0, atol=1e-6)


def test_transition_jerk_sees_a_seam_step():
    fps = 20.0
    pos = np.zeros((40, 1, 3))
    pos[25:, 0, 0] = 0.1  # a 10 cm jump right after a transition ending at frame 25
    peak, area = metrics.transition_jerk(pos, 20, 25, fps)
    # third differences of a unit step are 1, -2, 1: the peak is 2 * step * fps^3
    assert peak == pytest.approx(2 * 0.1 * fps ** 3)
    assert area == pytest.approx(4 * 0.1 * fps ** 2)
    smooth_peak, _ = metrics.transition_jerk(pos, 5, 10, fps)
    assert smooth_peak == 0.0
    with pytest.raises(ValueError, match="window"):
        metrics.transition_jerk(pos, 30, 50, fps)


def test_foot_height_and_penetration():
    j = np.zeros((4, 3, 3))
    j[:, 1, 2] = [0.1, 0.05, -0.02, 0.0]
    j[:, 2, 2] = [0.2, 0.2, 0.3, -0.04]
    h, pen = metrics.foot_height(j, (1, 2))
    assert h == pytest.approx((0.1 + 0.05 - 0.02 - 0.04) / 4)
    assert pen == pytest.approx((0.02 + 0.04) / 4)
    with pytest.raises(ValueError, match="foot joints"):
        metrics.foot_height(j, (5,))
