"""export/official/babel.py: reading a release checkout without importing it; named errors."""

from __future__ import annotations

import pickle

import numpy as np

import pytest

from export.official import babel, synthetic


@pytest.fixture
def release(tmp_path):
    info = synthetic.write_release(tmp_path, 64, seed=5)
    return tmp_path, info


def test_reads_labels_and_stats(release):
    root, info = release
    rel = babel.read_release(root)
    assert rel.used == info["used"] and rel.label_map == info["label"]
    assert rel.used_ids == [info["label"][n] for n in info["used"]]
    lengths, fallback = babel.default_lengths(rel)
    assert fallback == []
    for name in rel.used:
        s = info["stats"][info["label"][name]]
        assert lengths[name] == {"transition": int(sum(s["tr_len"]) / len(s["tr_len"])),
                                 "action": int(sum(s["S2_len"]) / len(s["S2_len"]))}


def test_missing_stats_label_falls_back(release):
    root, info = release
    stats = dict(info["stats"])
    gone = info["used"][0]
    del stats[info["label"][gone]]
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps(stats))
    lengths, fallback = babel.default_lengths(babel.read_release(root))
    assert fallback == [gone] and set(lengths) == set(info["used"])


def _label_file(root):
    return root / "data" / "datautils" / "babel_label.py"


def test_error_not_a_checkout(tmp_path):
    with pytest.raises(babel.ReleaseError, match="babel_label.py not found"):
        babel.read_release(tmp_path)


def test_error_missing_list(release):
    root, _ = release
    _label_file(root).write_text("label = {'transition': 4}\n")
    with pytest.raises(babel.ReleaseError, match="defines no label_over_twenty"):
        babel.read_labels(root)


def test_error_code_is_not_executed(release):
    root, _ = release
    _label_file(root).write_text("label = dict(transition=4)\nlabel_over_twenty = []\n")
    with pytest.raises(babel.ReleaseError, match="not a plain literal"):
        babel.read_labels(root)


def test_error_transition_id(release):
    root, _ = release
    _label_file(root).write_text("label = {'transition': 7, 'walk': 2}\nlabel_over_twenty = ['walk']\n")
    with pytest.raises(babel.ReleaseError, match="'transition': 4"):
        babel.read_labels(root)


def test_error_unknown_used_label(release):
    root, _ = release
    _label_file(root).write_text("label = {'transition': 4}\nlabel_over_twenty = ['fly']\n")
    with pytest.raises(babel.ReleaseError, match="fly"):
        babel.read_labels(root)


def test_error_stats_not_a_dict(release):
    root, _ = release
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps([1, 2]))
    with pytest.raises(babel.ReleaseError, match="holds a list"):
        babel.read_stats(root)


def test_error_stats_entry_without_lengths(release):
    root, _ = release
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps({3: {"tr_len": [1]}}))
    with pytest.raises(babel.ReleaseError, match="lacks tr_len / S2_len"):
        babel.read_stats(root)


class _Evil:
    def __reduce__(self):
        return (eval, ("1 + 1",))


def test_error_stats_refuses_other_classes(release):
    root, _ = release
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps({3: _Evil()}))
    with pytest.raises(babel.ReleaseError, match="not allowed"):
        babel.read_stats(root)


def test_stats_with_numpy_lengths(release):
    root, info = release
    stats = {k: {"tr_len": np.array(v["tr_len"]), "S2_len": [np.int64(x) for x in v["S2_len"]]}
             for k, v in info["stats"].items()}
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps(stats))
    assert babel.read_stats(root) == info["stats"]
