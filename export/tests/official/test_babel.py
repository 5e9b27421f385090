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


@pytest.mark.parametrize("text,why", [
    ("label = {'transition': 4}\n", "defines no label_over_twenty"),
    ("label = dict(transition=4)\nlabel_over_twenty = []\n", "not a plain literal"),  # the code is not executed
    ("label = {'transition': 7, 'walk': 2}\nlabel_over_twenty = ['walk']\n", "'transition': 4"),
    ("label = {'transition': 4}\nlabel_over_twenty = ['fly']\n", "fly"),
], ids=["missing list", "code is not executed", "transition id", "unknown used label"])
def test_error_in_the_label_file(release, text, why):
    root, _ = release
    _label_file(root).write_text(text)
    with pytest.raises(babel.ReleaseError, match=why):
        babel.read_labels(root)


class _Evil:
    def __reduce__(self):
        return (eval, ("1 + 1",))


@pytest.mark.parametrize("stats,why", [
    ([1, 2], "holds a list"),
    ({3: {"tr_len": [1]}}, "lacks tr_len / S2_len"),
    ({3: _Evil()}, "not allowed"),  # no class outside the allowed ones is unpickled
], ids=["not a dict", "entry without lengths", "other classes"])
def test_error_in_the_stats(release, stats, why):
    root, _ = release
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps(stats))
    with pytest.raises(babel.ReleaseError, match=why):
        babel.read_stats(root)


def test_stats_with_numpy_lengths(release):
    root, info = release
    stats = {k: {"tr_len": np.array(v["tr_len"]), "S2_len": [np.int64(x) for x in v["S2_len"]]}
             for k, v in info["stats"].items()}
    (root / "recursive" / "stats.pkl").write_bytes(pickle.dumps(stats))
    assert babel.read_stats(root) == info["stats"]
