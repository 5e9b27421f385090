import numpy as np
import pytest

from export import phases
from export.phases import Segment, clip_segments, joint_speed, label_segments, merge_segments, rest_lengths


def _motion(rest_a=20, move=40, rest_b=15, amp=0.3, fps=20.0):
    """(F, 22, 3): still, then one joint swings (a hand wave), then still again."""
    f = rest_a + move + rest_b
    p = np.zeros((f, 22, 3))
    p[:, :, 2] = np.linspace(0, 1, 22)
    t = np.arange(move) / fps
    p[rest_a:rest_a + move, 20, 0] = amp * np.sin(2 * np.pi * 1.5 * t)
    return p


def test_speed_is_the_fastest_joint():
    p = _motion()
    v = joint_speed(p, 20.0, smooth=1)
    # only joint 20 moves: peak speed amp * 2 pi * 1.5 ~ 2.8 m/s, far above the mean over 22 joints
    assert v.max() > 2.0
    assert v[:15].max() == 0.0


def test_rest_phases_found_at_both_ends():
    p = _motion(rest_a=20, move=40, rest_b=15)
    head, tail = rest_lengths(joint_speed(p, 20.0))
    # the smoothing widens the moving part by at most SMOOTH // 2 frames each side
    assert 20 - phases.SMOOTH // 2 - 1 <= head <= 20
    assert 15 - phases.SMOOTH // 2 - 1 <= tail <= 15
    segs = clip_segments(p, 20.0, "wave-left-hand")
    assert [s.label for s in segs] == ["stand", "wave-left-hand", "stand"]
    assert segs[0].end == head and segs[-1].start == len(p) - tail


def test_short_rest_and_locomotion_give_no_stand():
    p = _motion(rest_a=5, move=40, rest_b=30)
    head, tail = rest_lengths(joint_speed(p, 20.0))
    assert head == 0 and tail > 0
    assert [s.label for s in clip_segments(p, 20.0, "walk")] == ["walk"]


def test_still_clip_has_no_action_boundary():
    p = np.zeros((50, 22, 3))
    assert rest_lengths(joint_speed(p, 20.0)) == (0, 0)


def test_merge_joins_stand_across_a_junction():
    a = label_segments(30, "bow", 0, 10)  # bow, stand
    b = [Segment(s.start + 30, s.end + 30, s.label) for s in label_segments(40, "bow", 12, 0)]  # stand, bow
    merged = merge_segments(a + b)
    assert [(s.start, s.end, s.label) for s in merged] == [(0, 20, "bow"), (20, 42, "stand"), (42, 70, "bow")]
    with pytest.raises(ValueError, match="phases"):
        merge_segments([Segment(0, 5, "a"), Segment(6, 9, "b")])
    with pytest.raises(ValueError, match="phases"):
        label_segments(10, "bow", 5, 5)
