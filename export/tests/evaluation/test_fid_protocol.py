"""The FID protocol can fail (issue #14): identical samples give 0, disjoint real halves the floor,
a shifted sample lies above it."""

import numpy as np
import pytest

from export.evaluation import fid_protocol, metrics


def test_identical_zero_halves_floor_and_a_shift_above_it():
    rng = np.random.default_rng(0)
    real = rng.normal(size=(600, 4))
    assert metrics.fid(real, real) == pytest.approx(0.0, abs=1e-8)
    floors = []
    for _ in range(5):
        a, b = fid_protocol.halves(len(real), rng)
        assert not set(a) & set(b) and len(a) + len(b) == len(real)
        floors.append(metrics.fid(real[a], real[b]))
    floor = metrics.mean_interval(floors)
    assert 0.0 < floor[0] < 0.2  # 4-d unit Gaussians, 300 vs 300 samples
    a, b = fid_protocol.halves(len(real), rng)
    gen_same, floor_now = fid_protocol.fid_and_floor(rng.normal(size=(300, 4)), real[a], real[b])
    gen_shift, _ = fid_protocol.fid_and_floor(rng.normal(size=(300, 4)) + 1.0, real[a], real[b])
    assert fid_protocol.verdict([gen_same] * 3, floor) == "within noise"
    assert gen_shift > 3.0 and fid_protocol.verdict([gen_shift] * 3, floor) == "above the floor"
    assert fid_protocol.difference_verdict([0.01] * 3, [0.02] * 3, floor) == "within noise"
    assert fid_protocol.difference_verdict([0.01] * 3, [4.0] * 3, floor) == "lower"
    assert fid_protocol.difference_verdict([1.0, 0.5, 1.5], [1.3, 1.0, 1.6], [0.05] * 3) == "within noise"


def test_small_samples_are_flagged():
    assert fid_protocol.small_sample_note(108, 30) != ""
    assert fid_protocol.small_sample_note(300, 30) == ""
    with pytest.raises(ValueError, match="fid_protocol.halves: need at least 4"):
        fid_protocol.halves(3, np.random.default_rng(0))
