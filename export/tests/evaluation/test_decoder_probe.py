"""decoder-probe: per label and window kind, the judge on decoded vs real S_c of the same windows."""

import numpy as np
import pytest
import torch

from export.evaluation.decoder_probe import label_reconstruction, write
from export.models import MACVAEConfig
from export.tests.models.tiny import tiny_model
from export.training.examples import synthetic

pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def _data():
    d = synthetic("macvae", 24, 3, seed=1)
    d.style = d.style % 2  # the tiny model's two styles
    return d


def speed_judge(motions):
    """Logits over 3 labels from the mean frame-to-frame change of the pose vector (a deterministic judge
    that tells still from moving: label 0 = still, 2 = fast)."""
    speed = np.array([np.abs(np.diff(m, axis=0)).mean() if len(m) > 1 else 0.0 for m in motions])
    centres = np.array([0.0, 0.01, 0.05])
    return -np.abs(speed[:, None] - centres[None, :])


def test_rows_per_label_and_kind_judge_decoded_and_real_apart():
    d = _data()
    m = tiny_model(MACVAEConfig, ("a", "b", "c"))
    rows = label_reconstruction(m, d, speed_judge, per_label=4)
    kinds = {(r["label"], r["windows"]) for r in rows}
    expect = {(lab, "change" if p != a else "same") for lab, a, p in
              (("abc"[int(a)], int(a), int(p)) for a, p in zip(d.action, d.prev_action))}
    assert kinds == expect
    for r in rows:
        l = "abc".index(r["label"])
        sel = (d.action == l) & ((d.prev_action != l) if r["windows"] == "change" else (d.prev_action == l))
        assert r["n"] == min(4, int(sel.sum()))
        assert 0.0 <= r["decoded_top1"] <= 1.0 and 0.0 <= r["real_top1"] <= 1.0
    # the real column is the judge on the real S_c: a judge that always says label 0 scores 1 on label a only
    always_a = lambda ms: np.tile([1.0, 0.0, 0.0], (len(ms), 1))
    for r in label_reconstruction(m, d, always_a, per_label=4):
        assert r["real_top1"] == r["decoded_top1"] == (1.0 if r["label"] == "a" else 0.0)


def test_decoded_column_follows_the_decoder():
    """An untrained decoder from a posterior mean differs from the real S_c: a judge keyed to the real
    motion of a window scores it 1 on real and not on decoded (the probe can fail)."""
    d = _data()
    m = tiny_model(MACVAEConfig, ("a", "b", "c"))
    real_sc = {int(i): d.frames[i, d.prev_len[i] + d.trans_len[i]:d.prev_len[i] + d.trans_len[i] + d.curr_len[i]].numpy()
               for i in range(len(d))}

    def exact(ms):
        out = np.zeros((len(ms), 4))  # column 3: "not a real S_c", never a label
        for j, mo in enumerate(ms):
            hit = [i for i, r in real_sc.items() if r.shape == mo.shape and np.allclose(r, mo, atol=1e-6)]
            out[j, int(d.action[hit[0]]) if hit else 3] = 1.0
        return out
    rows = label_reconstruction(m, d, exact, per_label=4)
    assert all(r["real_top1"] == 1.0 for r in rows)
    assert all(r["decoded_top1"] == 0.0 for r in rows)


def test_write_names_blind_and_lost_labels(tmp_path):
    rows = [{"label": "kick", "windows": "same", "n": 4, "decoded_top1": 0.0, "real_top1": 0.0},
            {"label": "wave", "windows": "same", "n": 4, "decoded_top1": 0.0, "real_top1": 1.0},
            {"label": "walk", "windows": "same", "n": 4, "decoded_top1": 1.0, "real_top1": 1.0}]
    jp, mp = write(rows, str(tmp_path / "p"), "python -m export decoder-probe --ckpt x")
    text = open(mp).read()
    assert "does not see on real windows (real top-1 < 0.5 in some row): kick." in text
    assert "does not reproduce (< 0.5): wave." in text
    assert "| walk | same | 4 | 1.00 | 1.00 |" in text


def _wave(phase: float, amp: float = 0.05, frames: int = 60, wrist: int = 21) -> np.ndarray:
    """(frames, 22, 3) joints: everything at rest but one wrist swinging sideways (period 8 frames)."""
    j = np.zeros((frames, 22, 3))
    j[:, wrist, 2] = 0.6  # raised
    j[:, wrist, 0] = amp * np.sin(2 * np.pi * np.arange(frames) / 8 + phase)
    return j


def test_oscillation_tells_a_wave_from_a_raised_hand_and_its_phase():
    from export.evaluation.decoder_probe import oscillation
    real = [_wave(0.0), _wave(1.0, wrist=20)]
    same = oscillation(real, real)
    assert same["fast_amplitude"] == pytest.approx(1.0) and same["fast_correlation"] == pytest.approx(1.0)
    raised = oscillation([_wave(0.0, amp=0.0), _wave(1.0, amp=0.0, wrist=20)], real)  # a still raised hand
    assert raised["fast_amplitude"] < 1e-6
    damped = oscillation([_wave(0.0, amp=0.005), _wave(1.0, amp=0.005, wrist=20)], real)  # in phase, 10x smaller
    assert damped["fast_amplitude"] == pytest.approx(0.1, rel=1e-3) and damped["fast_correlation"] == pytest.approx(1.0)
    opposite = oscillation([_wave(np.pi), _wave(1.0 + np.pi, wrist=20)], real)
    assert opposite["fast_correlation"] == pytest.approx(-1.0, abs=1e-6)
    quarter = oscillation([_wave(np.pi / 2), _wave(1.0 + np.pi / 2, wrist=20)], real)
    assert abs(quarter["fast_correlation"]) < 0.1 and quarter["fast_amplitude"] == pytest.approx(1.0, rel=0.05)
    # the wrist that moves in the REAL motion is the one compared: the other wrist's motion does not count
    other = oscillation([_wave(0.0, wrist=20)], [_wave(0.0, wrist=21)])
    assert other["fast_amplitude"] < 1e-6
    assert np.isnan(oscillation([_wave(0.0)], [_wave(0.0, amp=0.0)])["fast_amplitude"])  # a still real wrist


def test_rows_carry_the_oscillation_figures_with_a_joints_function():
    d = _data()
    m = tiny_model(MACVAEConfig, ("a", "b", "c"))
    fake_joints = lambda ms: [np.repeat(mo[:, None, :3], 22, axis=1) for mo in ms]  # any (L, 22, 3) map
    rows = label_reconstruction(m, d, speed_judge, per_label=4, joints=fake_joints)
    assert all({"fast_amplitude", "fast_correlation"} <= set(r) for r in rows)
    assert all("fast_amplitude" not in r for r in label_reconstruction(m, d, speed_judge, per_label=4))
