"""Splits by take and boundary categories (issue #14)."""

import pytest

from export.data import take_split
from export.data.take_split import TakeStats


def _takes():
    out = []
    for c in range(4):  # four dataset-2 gestures with 7 styles each; one style rests between repetitions
        for s in range(7):
            sg = 40 if s == 3 else 0
            out.append(TakeStats(f"2:g{c}:s{s}", f"2:g{c}", 1000 + 10 * s, sg, 20 + sg))
    for c in range(3):  # dataset-1 contents with 15 single-clip takes, a few with rests
        for s in range(15):
            out.append(TakeStats(f"1:h{c}:s{s}", f"1:h{c}", 100, 1 if s < 3 else 0, 1 if s < 3 else 0))
    out.append(TakeStats("1:alone:s0", "1:alone", 100, 1, 1))  # a content with one take
    return out


def test_no_take_in_two_splits_and_test_holds_a_quarter_of_stand_gesture():
    takes = _takes()
    split = take_split.assign_splits(takes)
    assert set(split) == {t.take for t in takes} and set(split.values()) == {"train", "val", "test"}
    sg = {sp: sum(t.stand_gesture for t in takes if split[t.take] == sp) for sp in ("train", "val", "test")}
    total = sum(sg.values())
    assert take_split.TEST_BOUNDARY_SHARE <= sg["test"] / total <= take_split.MAX_BOUNDARY_SHARE
    assert split["1:alone:s0"] == "train"
    for stratum in {t.stratum for t in takes}:  # every stratum keeps training data
        assert any(split[t.take] == "train" for t in takes if t.stratum == stratum), stratum
    # dataset 1's rests are spread over several takes: those strata keep some for training
    assert all(any(split[t.take] == "train" and t.stand_gesture for t in takes if t.stratum == f"1:h{c}")
               for c in range(3))
    assert take_split.assign_splits(takes) == split  # deterministic
    with pytest.raises(ValueError, match="take_split.assign_splits: a take id appears twice"):
        take_split.assign_splits(takes + takes[:1])


def test_categories_and_distinct_boundaries():
    assert take_split.category("wave", "wave") == "same_label"
    assert take_split.category("stand", "wave") == "stand_to_gesture"
    assert take_split.category("bow", "stand") == "gesture_to_stand"
    assert take_split.category("bow", "wave") == "gesture_to_gesture"
    assert take_split.category("walk", "walk") == "locomotion"
    seqs = [{"split": "test", "split_v1": "train", "take": "t"}, {"split": "train", "split_v1": "train", "take": "u"}]
    w = lambda seq, start, lp, a, b: {"seq": seq, "start": start, "len_p": lp, "label_p": a, "label_c": b, "mirrored": False}
    wins = [w(0, 0, 40, "wave", "wave"), w(0, 10, 30, "wave", "wave"),  # two crops of one boundary
            w(0, 50, 20, "stand", "wave"), w(1, 0, 30, "bow", "stand")]
    assert take_split.distinct_boundaries(wins, seqs) == {
        "test": {"same_label": 1, "stand_to_gesture": 1, "gesture_to_stand": 0, "gesture_to_gesture": 0, "locomotion": 0},
        "train": {"same_label": 0, "stand_to_gesture": 0, "gesture_to_stand": 1, "gesture_to_gesture": 0, "locomotion": 0}}
    lk = take_split.leakage(wins, seqs)
    assert lk["boundaries"] == 2 and lk["in_v1_train"] == 2 and lk["takes_in_several_splits"] == 0
