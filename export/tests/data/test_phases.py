import numpy as np
import pytest

from export.data import phases
from export.data.phases import STAND, joint_speed, rest_mask, segments_from_rest, sequence_segments


def _standing(f):
    """(F, 22, 3): an upright body at rest, wrists hanging at hip height."""
    p = np.zeros((f, 22, 3))
    p[:, :, 2] = 1.0
    p[:, phases.NECK, 2] = 1.5
    p[:, phases.LEFT_WRIST] = [0.2, 0.0, 0.9]
    p[:, phases.RIGHT_WRIST] = [-0.2, 0.0, 0.9]
    return p


def _raise(p, a, b, fps=20.0):
    """Left wrist goes up to head height and back down over frames [a, b)."""
    t = np.sin(np.pi * np.arange(b - a) / (b - a)) ** 2
    p[a:b, phases.LEFT_WRIST, 2] = 0.9 + 0.8 * t
    return p


def test_speed_is_the_fastest_joint():
    p = _raise(_standing(60), 20, 40)
    v = joint_speed(p, 20.0, smooth=1)
    assert v.max() > 1.0  # one wrist, ~1.6 m/s at its fastest; the mean over 22 joints is ~0.07
    assert v[:18].max() == 0.0


def test_rest_phases_anywhere_in_a_sequence():
    p = _raise(_raise(_standing(120), 20, 45), 70, 95)
    segs = sequence_segments(p, 20.0, "raise-up-left-hand")
    assert [s.label for s in segs] == [STAND, "raise-up-left-hand", STAND, "raise-up-left-hand", STAND]
    assert segs[0].start == 0 and segs[-1].end == 120
    for s, (a, b) in zip(segs[1::2], [(20, 45), (70, 95)]):
        # the motion is inside the labelled action (smoothing widens it by a couple of frames)
        assert s.start <= a + 1 and s.end >= b - 1 and s.length <= (b - a) + 2 * phases.SMOOTH
    assert all(x.end == y.start for x, y in zip(segs, segs[1:]))


def test_a_held_raise_or_bow_is_not_rest():
    p = _standing(60)
    p[:, phases.LEFT_WRIST, 2] = 1.7  # hand held up, not moving
    assert not rest_mask(p, 20.0).any()
    q = _standing(60)
    q[:, phases.NECK] = [0.0, -0.4, 1.3]  # trunk bent forward ~63 degrees, still
    assert not rest_mask(q, 20.0).any()


def test_short_rest_and_fidgets():
    rest = np.ones(60, bool)
    rest[10:14] = False  # 4-frame fidget between rests -> joins the rest
    rest[30:50] = False  # a real action
    segs = segments_from_rest(rest, "bow")
    assert [(s.start, s.end, s.label) for s in segs] == [(0, 30, STAND), (30, 50, "bow"), (50, 60, STAND)]
    rest = np.zeros(40, bool)
    rest[:5] = True  # too short to be a rest phase
    assert [(s.start, s.end, s.label) for s in segments_from_rest(rest, "bow")] == [(0, 40, "bow")]


def test_locomotion_and_still_sequences_keep_their_label():
    p = _standing(50)
    assert [s.label for s in sequence_segments(p, 20.0, "walk")] == ["walk"]
    assert [s.label for s in sequence_segments(p, 20.0, "bow")] == ["bow"]
    with pytest.raises(ValueError, match="phases"):
        sequence_segments(np.zeros((5, 10, 3)), 20.0, "bow")


def test_split_at_junctions_cuts_actions_not_stands():
    from export.data.phases import Segment, split_at_junctions
    segs = [Segment(0, 40, "wave-left-hand"), Segment(40, 60, STAND), Segment(60, 100, "wave-left-hand")]
    out = split_at_junctions(segs, [20, 50, 65])
    # 20 cuts the first wave (both parts >= 10 frames); 50 is inside a stand; 65 would leave 5 frames
    assert [(s.start, s.end, s.label) for s in out] == [
        (0, 20, "wave-left-hand"), (20, 40, "wave-left-hand"), (40, 60, STAND), (60, 100, "wave-left-hand")]
