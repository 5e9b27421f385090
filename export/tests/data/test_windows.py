import pytest

from export.data.phases import Segment
from export.data.windows import MAX_LEN, MIN_PREV, boundary_windows, sequence_windows, transition_lengths


def test_transition_rule():
    assert transition_lengths(30, 80) == (3, 5)  # 10 % each side, at most 5
    assert transition_lengths(9, 200) == (0, 5)
    with pytest.raises(ValueError, match="windows"):
        transition_lengths(0, 5)


def test_short_pair_is_one_window_covering_both():
    w = boundary_windows(Segment(0, 30, "stand"), Segment(30, 80, "bow"))
    assert len(w) == 1
    w = w[0]
    assert (w.start, w.len_p, w.len_t, w.len_c) == (0, 27, 8, 45)
    assert w.start + w.len_p == 30 - 3 and w.start + w.len_p + w.len_t == 30 + 5
    assert (w.label_p, w.label_c) == ("stand", "bow")


def test_long_pair_gives_several_crops_within_the_window():
    ws = boundary_windows(Segment(0, 300, "bow"), Segment(300, 500, "stand"))
    assert len(ws) >= 2
    assert len({(w.len_p, w.len_c) for w in ws}) == len(ws)
    for w in ws:
        assert w.length <= MAX_LEN and w.len_p >= MIN_PREV
        assert w.start + w.len_p == 295 and w.len_t == 10  # S_p ends at T, T straddles the boundary
        assert w.start >= 0


def test_no_window_without_enough_prev_or_across_same_label():
    assert boundary_windows(Segment(0, 3, "stand"), Segment(3, 50, "bow")) == []
    assert len(boundary_windows(Segment(0, 4, "stand"), Segment(4, 50, "bow"))) == 1
    with pytest.raises(ValueError, match="windows"):
        boundary_windows(Segment(0, 10, "bow"), Segment(10, 20, "bow"))
    with pytest.raises(ValueError, match="windows"):
        boundary_windows(Segment(0, 10, "bow"), Segment(11, 20, "stand"))


def test_sequence_windows_one_per_boundary_when_short():
    segs = [Segment(0, 20, "stand"), Segment(20, 60, "wave-left-hand"), Segment(60, 90, "stand")]
    ws = sequence_windows(segs)
    assert [(w.label_p, w.label_c, w.boundary) for w in ws] == [
        ("stand", "wave-left-hand", 20), ("wave-left-hand", "stand", 60)]


def test_junction_between_repetitions_gives_same_label_windows():
    segs = [Segment(0, 40, "raise-up-left-hand"), Segment(40, 90, "raise-up-left-hand")]
    with pytest.raises(ValueError, match="junction"):
        sequence_windows(segs)
    ws = sequence_windows(segs, junctions={40})
    assert len(ws) == 1 and ws[0].kind == "junction"
    assert (ws[0].label_p, ws[0].label_c, ws[0].len_t) == ("raise-up-left-hand", "raise-up-left-hand", 9)
    assert sequence_windows([Segment(0, 30, "stand"), Segment(30, 80, "bow")])[0].kind == "phase"
