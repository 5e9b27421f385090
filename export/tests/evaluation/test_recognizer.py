import math
from pathlib import Path

import numpy as np
import pytest
import torch

from export.evaluation.recognizer import (ActionRecognizer, RecognizerConfig, SegmentSet, load_recognizer,
                                          normalize_joints, save_recognizer)
from export.evaluation.recognizer_training import evaluate_accuracy, train_recognizer

J = 22


def _skeleton(n: int, t: int, rng: np.random.Generator) -> np.ndarray:
    """(n, t, J, 3) a crude standing body facing -Y: hips along x, joints scattered above."""
    base = rng.normal(0.0, 0.1, size=(J, 3)) + np.array([0.0, 0.0, 0.9])
    base[1] = [0.1, 0.0, 0.9]
    base[2] = [-0.1, 0.0, 0.9]
    base[0] = [0.0, 0.0, 0.9]
    return np.broadcast_to(base, (n, t, J, 3)).copy()


def _synthetic(n_per: int, rng: np.random.Generator, t: int = 40) -> SegmentSet:
    """Class 0: wrist (21) oscillates up/down; class 1: wrist swings sideways; class 2: pelvis walks."""
    joints, labels = [], []
    time = np.arange(t) / 20.0
    for c in range(3):
        x = _skeleton(n_per, t, rng)
        freq = rng.uniform(1.0, 2.0, size=(n_per, 1))
        phase = rng.uniform(0, 2 * math.pi, size=(n_per, 1))
        wave = 0.3 * np.sin(2 * math.pi * freq * time + phase)  # (n, t)
        if c == 0:
            x[:, :, 21, 2] += wave
        elif c == 1:
            x[:, :, 21, 0] += wave
        else:
            x[:, :, :, 1] -= (1.2 * time)[None, :, None]
        x += rng.normal(0, 0.01, size=x.shape)
        joints.append(x)
        labels += [c] * n_per
    joints = np.concatenate(joints).astype(np.float32)
    lengths = rng.integers(25, t + 1, size=len(labels))
    return SegmentSet(joints, lengths, np.array(labels))


def _yaw(x: np.ndarray, theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    r = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]], np.float32)
    return x @ r.T


def test_normalize_removes_start_position_and_heading():
    rng = np.random.default_rng(0)
    x = _synthetic(2, rng).joints
    moved = _yaw(x, 1.1) + np.array([3.0, -2.0, 0.0], np.float32)
    a = normalize_joints(torch.from_numpy(x))
    b = normalize_joints(torch.from_numpy(moved))
    torch.testing.assert_close(a, b, atol=1e-4, rtol=0)
    # frame 0 pelvis at the origin, hips across x, so facing -Y
    assert torch.allclose(a[:, 0, 0], torch.zeros(3), atol=1e-5)
    across = a[:, 0, 1] - a[:, 0, 2]
    assert torch.all(across[:, 0] > 0) and torch.allclose(across[:, 1], torch.zeros(len(x)), atol=1e-5)


@pytest.mark.parametrize("velocity", [False, True])
def test_padding_after_length_is_ignored_and_bad_input_raises(velocity):
    cfg = RecognizerConfig(labels=["a", "b", "c"], hidden=16, layers=2, velocity=velocity)
    model = ActionRecognizer(cfg).eval()
    x = torch.from_numpy(_synthetic(1, np.random.default_rng(1)).joints[:2])
    ln = torch.tensor([30, 30])
    y = x.clone()
    y[:, 30:] = 123.0
    with torch.no_grad():
        torch.testing.assert_close(model(x, ln)[0], model(y, ln)[0])
    with pytest.raises(ValueError, match="lengths"):
        model(x, torch.tensor([0, 5]))
    with pytest.raises(ValueError, match="expected joints"):
        model(x[..., :2], ln)


def test_training_separates_synthetic_actions_and_checkpoint_round_trips(tmp_path):
    torch.set_num_threads(1)
    rng = np.random.default_rng(2)
    train, val = _synthetic(40, rng), _synthetic(15, rng)
    cfg = RecognizerConfig(labels=["up", "side", "walk"], hidden=32, layers=1, epochs=25, lr=3e-3,
                           batch_size=16, min_crop=20)
    model, history = train_recognizer(cfg, train, val, log=lambda m: None)
    assert history[-1]["loss"] < history[0]["loss"]
    acc = evaluate_accuracy(model, val)
    assert acc >= 0.9, history[-3:]
    # heading and start position do not matter
    moved = SegmentSet(_yaw(val.joints, -2.0) + np.float32(5.0), val.lengths, val.labels)
    assert evaluate_accuracy(model, moved) == pytest.approx(acc, abs=0.02)
    save_recognizer(tmp_path / "r.pt", model, history)
    loaded, lcfg = load_recognizer(tmp_path / "r.pt")
    assert lcfg == cfg
    a = model.predict(val.joints, val.lengths)
    b = loaded.predict(val.joints, val.lengths)
    np.testing.assert_allclose(a[0], b[0], atol=1e-6)
    assert a[1].shape == (len(val.lengths), cfg.feature_dim)
    assert np.all(np.abs(a[1]) <= 1.0)  # tanh features


def test_config_and_loader_errors(tmp_path):
    with pytest.raises(ValueError, match="at least 2 labels"):
        RecognizerConfig(labels=["only"])
    with pytest.raises(FileNotFoundError, match="recognizer.load_recognizer"):
        load_recognizer(tmp_path / "missing.pt")
    torch.save({"x": 1}, tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="not a recognizer checkpoint"):
        load_recognizer(tmp_path / "bad.pt")


def test_velocity_input_and_checkpoints_without_it(tmp_path):
    """velocity doubles the GRU input (positions, then m/s); a checkpoint saved before the flag existed
    (no "velocity" in its config) loads as position-only, with the same outputs."""
    assert ActionRecognizer(RecognizerConfig(labels=["a", "b"], velocity=True)).gru.input_size == 2 * J * 3
    cfg = RecognizerConfig(labels=["a", "b"], hidden=8, layers=1)
    model = ActionRecognizer(cfg)
    save_recognizer(tmp_path / "r.pt", model, [])
    data = torch.load(tmp_path / "r.pt", weights_only=False)
    del data["config"]["velocity"]
    torch.save(data, tmp_path / "old.pt")
    old, ocfg = load_recognizer(tmp_path / "old.pt")
    assert ocfg.velocity is False and old.gru.input_size == J * 3
    x = _synthetic(1, np.random.default_rng(3)).joints[:2]
    np.testing.assert_allclose(old.predict(x, [30, 30])[0], model.predict(x, [30, 30])[0], atol=1e-6)
    # a still body has zero velocity input: shifting it in the world changes nothing
    fast = ActionRecognizer(RecognizerConfig(labels=["a", "b"], hidden=8, layers=1, velocity=True)).eval()
    still = np.broadcast_to(x[:1, :1], (1, 20, J, 3)).copy()
    np.testing.assert_allclose(fast.predict(still, [20])[0], fast.predict(still + np.float32(2.0), [20])[0], atol=1e-5)


def test_recognizer_path_prefers_the_explicit_file():
    from export.evaluation.recognizer import recognizer_path
    assert recognizer_path("runs/recognizer5/recognizer.pt") == Path("runs/recognizer5/recognizer.pt")
    assert recognizer_path(None, "/tmp/r") == Path("/tmp/r/recognizer/recognizer.pt")
