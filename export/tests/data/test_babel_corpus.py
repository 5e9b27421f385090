"""The BABEL + AMASS corpus build on synthetic files in the release layouts (export/data/babel_synthetic.py):
the corpus format, windows whose T is BABEL's transition segment, label_over_twenty, and each bad input
named, counted, and skipped while the build goes on."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from export.data import amass as amass_mod
from export.data import babel as babel_mod
from export.data import babel_corpus, babel_synthetic
from export.data.corpus_data import load_corpus
from export.data.windows import transition_lengths

pytestmark = pytest.mark.usefixtures("one_thread")


def add_bad_rows(root: Path) -> None:
    """A missing AMASS file, a label outside the map, a sequence too short, and a label outside
    label_over_twenty (jump), appended to train.json."""
    rows = json.loads((root / "babel" / "train.json").read_text())
    first = next(iter(rows.values()))
    rng = np.random.default_rng(9)
    babel_synthetic.amass_npz(root / "amass" / "SYNTH/short_poses.npz", 0.6, 60.0, rng)  # 12 frames at 20 fps
    babel_synthetic.amass_npz(root / "amass" / "SYNTH/odd_poses.npz", 6.0, 120.0, rng)
    lab = lambda name, a, b: {"proc_label": name, "raw_label": name, "act_cat": [name], "seg_id": name,  # noqa: E731
                              "start_t": a, "end_t": b}
    rows["missing"] = {**first, "feat_p": "SYNTH/nowhere_poses.npz"}
    rows["short"] = {**first, "feat_p": "SYNTH/short_poses.npz"}
    rows["odd"] = {"feat_p": "SYNTH/odd_poses.npz", "dur": 6.0, "seq_ann": {"labels": []},
                   "frame_ann": {"labels": [lab("walk", 0.0, 2.0), lab("moonwalk", 2.0, 3.0), lab("walk", 3.0, 4.0),
                                            lab("jump", 4.0, 6.0)]}}
    (root / "babel" / "train.json").write_text(json.dumps(rows))


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("babel")
    files = babel_synthetic.write(root, sequences=4, seed=1, seconds=(8.0, 10.0))
    add_bad_rows(root)
    out = root / "corpus"
    report = babel_corpus.build(Path(files["babel"]), Path(files["amass"]), Path(files["labels"]), out,
                                log=lambda *_: None)
    return root, files, out, report


def test_bad_inputs_are_named_counted_and_the_build_goes_on(built):
    root, _, out, report = built
    p = report["problems"]
    assert p["counts"] == {"MissingAmassFile": 1, "AmassError": 0, "LabelOutsideMap": 1, "SequenceTooShort": 1}
    assert "SYNTH/nowhere_poses.npz" in p["examples"]["MissingAmassFile"][0]
    assert "not found" in p["examples"]["MissingAmassFile"][0]
    assert "'moonwalk'" in p["examples"]["LabelOutsideMap"][0] and "train.json[odd]" in p["examples"]["LabelOutsideMap"][0]
    assert "12 frames at 20 fps, fewer than 20" in p["examples"]["SequenceTooShort"][0]
    c = load_corpus(out)
    names = [s["name"] for s in c.sequences]
    assert "missing" not in names and "short" not in names
    assert names.count("odd") == 1 and len(names) == 4 + 2 + 1  # the good rows and `odd` (one bad label) stay
    odd = c.sequences[names.index("odd")]
    assert [g["label"] for g in odd["segments"]] == ["walk", "walk", "jump"]  # moonwalk dropped, the rest kept
    md = (out / "report.md").read_text()
    assert "| LabelOutsideMap | 1 |" in md and "| MissingAmassFile | 1 |" in md
    assert json.loads((out / "build_info.json").read_text())["report"]["problems"]["counts"]["SequenceTooShort"] == 1


def test_corpus_format_and_frames_at_20_fps(built):
    root, files, out, _ = built
    c = load_corpus(out)
    assert c.info["source"] == "babel" and c.info["fps"] == 20 and c.styles == ["none"]
    assert c.labels == sorted(babel_synthetic.OVER_TWENTY)  # label_over_twenty (default)
    assert {w["split"] for w in c.windows} == {"train", "val"}
    seq = c.sequences[0]
    m = amass_mod.read_amass(Path(files["amass"]) / seq["feat_p"])
    step = m.fps / 20
    assert seq["length"] == int((m.frames - 1) // step) + 1
    k = 3  # output frame 3 sits exactly on input frame 3 * step (60/100/120 fps): the same rotation
    direct = amass_mod.to_frames(amass_mod.AmassMotion(m.poses[int(k * step)][None], m.trans[int(k * step)][None],
                                                       20.0, m.betas, m.gender, m.path))[0]
    np.testing.assert_allclose(c.sequence_motion(0)[k], direct, atol=2e-6)
    for w in c.iter_windows("train"):
        assert w.motion.shape == (w.len_p + w.len_t + w.len_c, 315) and len(w.motion) <= 120
        assert len(w.motion) >= babel_corpus.MIN_WINDOW


def test_transition_windows_take_babels_transition_segment_as_T(built):
    _, _, out, report = built
    c = load_corpus(out)
    trans = [w for w in c.windows if w["kind"] == "transition"]
    assert trans and report["windows"]["train"]["transition"] > 0
    for w in trans:
        segs = c.sequences[w["seq"]]["segments"]
        t = next(g for g in segs if g["transition"] and g["start"] == w["boundary"])
        prev = next(g for g in segs if not g["transition"] and g["end"] == t["start"] and g["label"] == w["label_p"])
        curr = next(g for g in segs if not g["transition"] and g["start"] == t["end"] and g["label"] == w["label_c"])
        t_p, t_c = transition_lengths(prev["end"] - prev["start"], curr["end"] - curr["start"])
        assert w["start"] + w["len_p"] == t["start"] - t_p           # T starts t_p frames before BABEL's segment
        assert w["len_t"] == (t["end"] - t["start"]) + t_p + t_c     # and ends t_c frames after it
        assert w["babel_ids"] == [babel_synthetic.LABELS[w["label_p"]], babel_synthetic.LABELS[w["label_c"]]]
    assert any(w["kind"] == "phase" for w in c.windows)  # adjacent actions without one: the carved transition


def test_label_over_twenty_is_an_option(built, tmp_path):
    root, files, _, report = built
    assert report["windows_label_not_used"] >= 1  # the walk | jump window of `odd`
    out = tmp_path / "all"
    babel_corpus.build(Path(files["babel"]), Path(files["amass"]), Path(files["labels"]), out,
                       label_over_twenty=False, log=lambda *_: None)
    c = load_corpus(out)
    assert "jump" in c.labels and ("walk", "jump") in c.pairs("train")


def test_release_reader_errors_name_the_file_and_row(tmp_path):
    with pytest.raises(babel_mod.BabelError, match="release file .*val.json not found"):
        babel_mod.read_release(tmp_path, "val")
    with pytest.raises(babel_mod.BabelError, match=r"x\.json\[s1\] has no feat_p"):
        babel_mod.parse_release({"s1": {"dur": 3}}, "train", "x.json")
    with pytest.raises(babel_mod.BabelError, match="lacks numeric start_t"):
        babel_mod.parse_release({"s1": {"feat_p": "a.npz", "frame_ann": {"labels": [{"proc_label": "walk"}]}}},
                                "train", "x.json")
    lm = babel_mod.LabelMap({"walk": 1, "transition": 4}, ("walk",), "babel_label.py")
    with pytest.raises(babel_mod.LabelOutsideMap, match="label 'fly' of here is not in the label map babel_label.py"):
        lm.check("fly", "here")


def test_amass_reader_errors(tmp_path):
    with pytest.raises(amass_mod.MissingAmassFile, match="nope.npz not found"):
        amass_mod.read_amass(tmp_path / "nope.npz")
    np.savez(tmp_path / "bad.npz", poses=np.zeros((5, 66)), trans=np.zeros((5, 3)), mocap_framerate=60.0)
    with pytest.raises(amass_mod.AmassError, match=r"`poses` has shape \(5, 66\), expected \(T, 156\)"):
        amass_mod.read_amass(tmp_path / "bad.npz")
    np.savez(tmp_path / "rate.npz", poses=np.zeros((5, 156)), trans=np.zeros((5, 3)))
    with pytest.raises(amass_mod.AmassError, match="has no `mocap_framerate`"):
        amass_mod.read_amass(tmp_path / "rate.npz")
