"""Motion finishing (export/finishing, the twin of src/core/finish) on constructed motions: a 5 cm pop
becomes a smooth offset gone after N frames, a sliding planted foot stops (also at ACTOR's 0.4 m/s), a pin out of the leg's reach keeps the foot on
the floor, an
already continuous seam is left alone, a body 5 cm under the floor is lifted onto it, a jump stays in the air; causality; the committed parity fixture regenerates."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from export.body.asset import load_body
from export.finishing import finish_body, finish_motion, seam_frames, steps_of
from export.finishing.fixture import finish_fixture, pose, standing_height, to_frame
from export.finishing.kernels import decay_at, forward_kinematics, write_decay
from export.paths import BODY, FIXTURES

pytestmark = pytest.mark.skipif(not BODY.exists(), reason="needs public/models/body.bin")
SEAMS = dict(seams=True, ground=False, feet=False)


@pytest.fixture(scope="module")
def body():
    return finish_body(load_body(BODY))


def motion(T, aa_of, trans_of):
    return np.stack([to_frame(aa_of(t), trans_of(t)) for t in range(T)])


def soles(frames, rest, sole_y):
    _, P = forward_kinematics(frames, rest)
    feet = [7, 8, 10, 11]
    return P[:, feet, 2] - (rest[feet, 1] - sole_y), P


def test_quintic_decay():
    d = write_decay(1.0, 0.0, 10)
    for t in np.linspace(0, 10, 21):
        u = t / 10
        assert decay_at(d, t) == pytest.approx(1 - 10 * u**3 + 15 * u**4 - 6 * u**5, abs=1e-12)
    d = write_decay(0.05, -0.004, 10)
    assert decay_at(d, 0) == pytest.approx(0.05)
    assert (decay_at(d, 1e-6) - decay_at(d, 0)) / 1e-6 == pytest.approx(-0.004, abs=1e-5)
    assert decay_at(d, d[3]) == 0 and decay_at(d, 50) == 0
    assert (seam_frames(9, 60), seam_frames(0, 60), seam_frames(40, 60), seam_frames(9, 5)) == (9, 6, 20, 4)


def test_pop_becomes_a_smooth_offset_gone_after_n_frames(body):
    rest, sole_y = body
    stand = pose(0)
    h = standing_height(stand, rest, sole_y)
    raw = motion(40, lambda t: stand, lambda t: [0.0 if t < 20 else 0.05, 0.0, h])
    out, reports = finish_motion(raw, rest, sole_y, [(0, 0), (20, 10)], **SEAMS)
    n = seam_frames(10, 20)
    x = out[:, 312].astype(np.float64)
    assert abs(x[20]) < 1e-7  # the seam frame continues the previous (resting) motion
    assert np.all(np.diff(x[19:20 + n + 1]) >= -1e-7)
    assert np.max(np.diff(x[19:20 + n + 1])) < 0.05 / n * 1.9
    np.testing.assert_array_equal(out[20 + n:], raw[20 + n:])
    assert reports[1]["seam_cm"] == pytest.approx(5, abs=1e-3) and reports[0]["seam_cm"] == 0


def test_sliding_planted_foot_stops_sliding(body):
    rest, sole_y = body
    bent = pose(0.35)
    hb = standing_height(bent, rest, sole_y)
    raw = motion(40, lambda t: bent, lambda t: [0.0025 * t, 0.0, hb])
    out, reports = finish_motion(raw, rest, sole_y, [(0, 0)])
    _, P = forward_kinematics(out, rest)
    _, R = forward_kinematics(raw, rest)
    for a in (7, 8):
        assert np.max(np.linalg.norm(P[:, a, :2] - P[0, a, :2], axis=-1)) < 0.002
        assert R[-1, a, 0] - R[0, a, 0] == pytest.approx(0.0975, abs=1e-3)
    assert P[-1, 0, 0] - P[0, 0, 0] == pytest.approx(0.0975, abs=1e-4)  # the pelvis moves as generated
    assert reports[0]["locked_frames"] == 40


def test_foot_planted_while_the_body_skates_at_0_4_m_s_stops_sliding(body):
    """ACTOR's first step: planted feet slide up to 2 cm per frame; the old 0.25 m/s threshold never locked them."""
    rest, sole_y = body
    bent = pose(0.35)
    hb = standing_height(bent, rest, sole_y)
    out, reports = finish_motion(motion(12, lambda t: bent, lambda t: [0.02 * t, 0.0, hb]), rest, sole_y, [(0, 0)])
    _, P = forward_kinematics(out, rest)
    for a in (7, 8):
        assert np.max(np.linalg.norm(P[:, a, :2] - P[0, a, :2], axis=-1)) < 0.002
    assert P[-1, 0, 0] - P[0, 0, 0] == pytest.approx(0.22, abs=1e-4)
    assert reports[0]["locked_frames"] == 12 and reports[0]["foot_lock_cm"] > 21


def test_pin_out_of_the_legs_reach_makes_the_feet_step_in_turn(body, monkeypatch):
    """Nearly straight legs gliding at 0.3 m/s (ACTOR's gliding walk): the pins fall out of reach after a
    few frames. The feet then step, one at a time, instead of sliding along the floor (which the reach
    clamp alone did) or staying pinned (which straightened the leg and lifted the foot off the floor)."""
    import export.finishing.finish as F
    rest, sole_y = body
    straight = pose(0.1)
    hs = standing_height(straight, rest, sole_y)
    raw = motion(40, lambda t: straight, lambda t: [0.015 * t, 0.0, hs])
    out, reports = finish_motion(raw, rest, sole_y, [(0, 0)])
    h, P = soles(out, rest, sole_y)
    assert np.max(np.abs(h.min(axis=1))) < 0.002  # a foot is on the floor in every frame: never both up
    assert np.linalg.norm(P[3, 7, :2] - P[0, 7, :2]) < 0.002  # pinned while the leg reaches
    lifted = h[:, :2] > 0.01  # (T, 2) ankle soles off the floor
    assert lifted.any(axis=0).all() and not (lifted[:, 0] & lifted[:, 1]).any()  # both feet step, in turn
    assert h[:, :2].max() <= F.STEP_LIFT + 1e-3
    assert reports[0]["foot_steps"] >= 4
    on = h[:-1, :2] < 0.005
    speed = np.linalg.norm(np.diff(P[:, [7, 8], :2], axis=0), axis=-1) * 20  # (T-1, 2) m/s
    assert speed[on].mean() < 0.1  # on the floor the feet (nearly) stand still; the body glides at 0.3 m/s
    assert P[-1, 7, 0] - P[0, 7, 0] > 0.3  # and they travel with the body
    monkeypatch.setattr(F, "STEP_FRAMES", 0)  # no steps: the reach clamp drags the pins along the floor
    slid, _ = finish_motion(raw, rest, sole_y, [(0, 0)])
    h2, P2 = soles(slid, rest, sole_y)
    on2 = h2[:-1, :2] < 0.005
    assert (np.linalg.norm(np.diff(P2[:, [7, 8], :2], axis=0), axis=-1) * 20)[on2].mean() > 0.15
    monkeypatch.setattr(F, "LOCK_REACH", 1e6)  # without the clamp either: the straightened leg lifts the foot
    stuck, _ = finish_motion(raw, rest, sole_y, [(0, 0)])
    assert soles(stuck, rest, sole_y)[0].min(axis=1).max() > 0.01


def test_continuous_seam_is_left_alone(body):
    """An interpolated stop after a walk (6 cm per frame, then 1 cm) stays as generated; with a 10 cm pop it is smoothed."""
    rest, sole_y = body
    stand = pose(0)
    h = standing_height(stand, rest, sole_y)
    x = lambda t: 0.06 * t if t < 20 else 0.06 * 19 + 0.01 * (t - 19)  # noqa: E731
    raw = motion(40, lambda t: stand, lambda t: [x(t), 0.0, h])
    out, reports = finish_motion(raw, rest, sole_y, [(0, 0), (20, 10)], **SEAMS)
    np.testing.assert_array_equal(out, raw)
    assert reports[1]["seam_cm"] == 0
    popped = motion(40, lambda t: stand, lambda t: [x(t) + (0.0 if t < 20 else 0.1), 0.0, h])
    out, reports = finish_motion(popped, rest, sole_y, [(0, 0), (20, 10)], **SEAMS)
    assert reports[1]["seam_cm"] > 5 and out[20, 312] - out[19, 312] < 0.07


def test_pop_then_freeze_seam_is_smoothed(body):
    """2 cm per frame, a 2 cm pop at the seam, then still (MACVAE's pop and freeze): inertialized (the former
    ratio 1.2 left it alone); frame 20 lands half-way between the two velocities and the body comes to rest."""
    rest, sole_y = body
    stand = pose(0)
    h = standing_height(stand, rest, sole_y)
    x = lambda t: 0.02 * t if t < 20 else 0.4  # noqa: E731
    raw = motion(40, lambda t: stand, lambda t: [x(t), 0.0, h])
    out, reports = finish_motion(raw, rest, sole_y, [(0, 0), (20, 10)], **SEAMS)
    assert reports[1]["seam_cm"] > 0
    step = np.diff(out[:, 312].astype(np.float64))
    assert abs(step[19] - 0.01) < 1e-5
    assert step[19:].min() >= -1e-5 and step[19:].max() <= 0.0201
    assert abs(out[-1, 312] - 0.4) < 1e-5


def test_body_under_the_floor_is_lifted_onto_it_smoothly(body):
    rest, sole_y = body
    stand = pose(0)
    h = standing_height(stand, rest, sole_y)
    raw = motion(60, lambda t: stand, lambda t: [0.0, 0.0, h - (0.05 if t < 30 else 0.07)])
    steps = [(0, 0), (30, 9)]
    out, reports = finish_motion(raw, rest, sole_y, steps, seams=False, ground=True, feet=False)
    s, _ = soles(out, rest, sole_y)
    np.testing.assert_allclose(s[:30].min(axis=1), 0, atol=1e-5)
    np.testing.assert_allclose(s[39:].min(axis=1), 0, atol=1e-5)
    assert reports[0]["ground_lift_cm"] == pytest.approx(5, abs=1e-4)
    assert reports[1]["ground_lift_cm"] == pytest.approx(7, abs=1e-4)
    lift = out[:, 314].astype(np.float64) - raw[:, 314]
    assert np.max(np.abs(np.diff(lift))) < 0.0045  # no jump: at most the quintic's peak rate
    full, _ = finish_motion(raw, rest, sole_y, steps)
    s, _ = soles(full, rest, sole_y)
    assert s.min() > -1e-4
    assert np.max(np.abs(np.diff(full[:, 314].astype(np.float64)))) < 1e-4  # the raw 2 cm drop is gone


def test_jump_is_left_in_the_air(body):
    rest, sole_y = body
    stand = pose(0)
    h = standing_height(stand, rest, sole_y)
    z = lambda t: 0.3 * np.sin(np.pi * (t - 14) / 16) if 15 <= t < 30 else 0.0  # noqa: E731
    raw = motion(50, lambda t: stand, lambda t: [0.0, 0.0, h + z(t)])
    steps = [(0, 0), (20, 6), (35, 6)]
    gf, _ = finish_motion(raw, rest, sole_y, steps, seams=False, ground=True, feet=True)
    np.testing.assert_allclose(gf[:, 314], raw[:, 314], atol=1e-6)
    out, reports = finish_motion(raw, rest, sole_y, steps)
    assert np.max(np.abs(out[:, 314] - raw[:, 314])) < 0.025
    s, _ = soles(out, rest, sole_y)
    assert s[15:30].min() > 0.05
    assert all(abs(r["ground_lift_cm"]) < 1e-5 for r in reports)
    air = motion(30, lambda t: stand, lambda t: [0.0, 0.0, h + (0.0 if t < 15 else 0.3)])
    a, rep = finish_motion(air, rest, sole_y, [(0, 0), (15, 0)], seams=False)
    assert rep[1]["planted_frames"] == 0 and rep[1]["locked_frames"] == 0
    np.testing.assert_allclose(a[15:, 314], h + 0.3, atol=1e-6)


def test_causal_prefixes_off_and_step_spans(body):
    rest, sole_y = body
    fx = json.loads((FIXTURES / "finish.json").read_text())
    frames = np.asarray(fx["frames"], np.float32)
    steps = [tuple(s) for s in fx["steps"]]
    whole, reports = finish_motion(frames, rest, sole_y, steps)
    part, rp = finish_motion(frames[:32], rest, sole_y, steps[:2])
    np.testing.assert_array_equal(part, whole[:32])
    assert rp == reports[:2]
    off, _ = finish_motion(frames, rest, sole_y, steps, seams=False, ground=False, feet=False)
    np.testing.assert_array_equal(off, frames)
    spans = [SimpleNamespace(trans_start=0, action_start=0), SimpleNamespace(trans_start=16, action_start=24),
             SimpleNamespace(trans_start=32, action_start=42), SimpleNamespace(trans_start=48, action_start=56)]
    np.testing.assert_array_equal(finish_motion(frames, rest, sole_y, spans)[0], whole)
    assert steps_of([0, 8, 10], [16, 8, 6]) == [(0, 0), (16, 8), (32, 10)]
    with pytest.raises(ValueError, match="first step starts at frame 1"):
        finish_motion(frames, rest, sole_y, [(1, 0)])


def test_committed_fixture_equals_regeneration():
    committed = json.loads((FIXTURES / "finish.json").read_text())
    fresh = json.loads(json.dumps(finish_fixture(BODY)))
    assert committed["body_sha256"] == fresh["body_sha256"], "public/models/body.bin changed: python -m export fixtures finish"
    assert committed["steps"] == fresh["steps"] and set(committed["cases"]) == set(fresh["cases"])
    np.testing.assert_allclose(committed["frames"], fresh["frames"], rtol=0, atol=1e-12)
    for name, c in committed["cases"].items():
        np.testing.assert_allclose(c["frames"], fresh["cases"][name]["frames"], rtol=0, atol=1e-12, err_msg=name)
        for a, b in zip(c["reports"], fresh["cases"][name]["reports"]):
            assert a.keys() == b.keys()
            np.testing.assert_allclose([a[k] for k in a], [b[k] for k in a], rtol=0, atol=1e-9, err_msg=name)
