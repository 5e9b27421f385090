import json
import math

import numpy as np
import pytest
import torch

from export.evaluation.eval_data import EvalData, Windows
from export.evaluation.evaluate import run
from export.evaluation.long_term import label_walks
from export.evaluation.recognizer import ActionRecognizer, RecognizerConfig
from export.evaluation.report import write_report
from export.evaluation.settings import QUICK, out_of_time
from export.geometry import frame as frame_mod
from export.geometry import rotations as rot
from export.geometry.skeleton import PARENTS
from export.models import Actor, ActorConfig, MACVAE, MACVAEConfig

LABELS = ["stand", "walk", "wave"]


def _rest() -> np.ndarray:
    g = np.random.default_rng(0)
    off = g.normal(0, 0.08, size=(52, 3)) + np.array([0.0, 0.1, 0.0])
    off[1], off[2] = [0.1, -0.05, 0.0], [-0.1, -0.05, 0.0]
    for leg in (4, 5, 7, 8):
        off[leg] = [0.0, -0.4, 0.0]
    rest = np.zeros((52, 3))
    for j in range(1, 52):
        rest[j] = rest[PARENTS[j]] + off[j]
    return rest.astype(np.float32)


def _motion(label: int, n: int, g: np.random.Generator, heading: float) -> np.ndarray:
    t = np.arange(n) / 20.0
    aa = np.zeros((n, 52, 3))
    aa[:, 1:22] = g.normal(0, 0.05, size=(1, 21, 3))
    if label == 2:  # wave: right shoulder swings
        aa[:, 17, 2] = 1.2 * np.sin(2 * math.pi * 1.5 * t)
    if label == 1:  # walk: legs swing
        aa[:, 1, 0] = 0.5 * np.sin(2 * math.pi * t)
        aa[:, 2, 0] = -0.5 * np.sin(2 * math.pi * t)
    r = rot.axis_angle_to_matrix(torch.from_numpy(aa))
    r[:, 0] = rot.rot_z(torch.tensor(heading, dtype=torch.float64)) @ rot.rot_x(torch.tensor(math.pi / 2, dtype=torch.float64))
    speed = 1.0 if label == 1 else 0.0
    d = np.array([math.sin(heading), -math.cos(heading), 0.0])
    trans = np.array([0.0, 0.0, 0.9]) + speed * t[:, None] * d
    return frame_mod.pack(r, torch.from_numpy(trans)).numpy().astype(np.float32)


def _windows(n: int, g: np.random.Generator) -> Windows:
    lp, lt, lc = 30, 6, 40
    frames = np.zeros((n, 120, 315), np.float32)
    pa, a = g.integers(0, 3, n), g.integers(0, 3, n)
    for i in range(n):
        h = g.uniform(-3, 3)
        prev = _motion(int(pa[i]), lp + lt // 2, g, h)
        cur = _motion(int(a[i]), lc + lt - lt // 2, g, h)
        cur[:, 312:314] += prev[-1, 312:314] - cur[0, 312:314]
        frames[i, :lp + lt + lc] = np.concatenate([prev, cur])
    full = lambda v: np.full(n, v, np.int64)
    return Windows(frames, full(lp), full(lt), full(lc), pa, a, full(0))


@pytest.fixture(scope="module")
def setup():
    torch.manual_seed(0)
    g = np.random.default_rng(0)
    wins = {"train": _windows(30, g), "val": _windows(12, g), "test": _windows(24, g)}
    segs = {(k, False): [w.part(i, "curr") for i in range(len(w))] for k, w in wins.items()}
    seg_labels = {(k, False): w.action for k, w in wins.items()}
    data = EvalData(LABELS, _rest(), list(PARENTS), wins, segs, seg_labels)
    rec = ActionRecognizer(RecognizerConfig(labels=LABELS, hidden=16, layers=1)).eval()
    mcfg = dict(labels=tuple(LABELS), d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32)
    models = {"actor": Actor(ActorConfig(labels=tuple(LABELS), d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32)).eval(),
              "macvae": MACVAE(MACVAEConfig(**mcfg)).eval(),
              "macvae_zero_canon": MACVAE(MACVAEConfig(**mcfg, canon="zero")).eval()}
    res = run(data, rec, models, QUICK, log=lambda m: None)
    return data, res


def _is_triple(t) -> bool:
    return isinstance(t, list) and len(t) == 3 and t[1] - 1e-9 <= t[0] <= t[2] + 1e-9


def test_every_metric_is_a_triple_with_the_expected_keys(setup):
    _, res = setup
    for method in ("real_train", "real_test", "macvae", "actor", "macvae_zero_canon"):
        for m in ("fid_train", "fid_test", "top1", "top5", "diversity", "multimodality"):
            assert _is_triple(res[f"action.{method}.{m}"]), (method, m)
    for method in ("real_test", "macvae", "actor_interp", "actor_interp_aligned", "macvae_zero_canon"):
        for m in ("fid_train", "fid_test", "peak_jerk", "jerk_area"):
            assert _is_triple(res[f"transition.{method}.{m}"]), (method, m)
    for method in ("macvae", "macvae_zero_canon", "actor_interp", "actor_interp_aligned"):
        for m in ("top1", "foot_height", "penetration", "transition_fid"):
            steps = res[f"long_term.{method}.{m}"]
            assert len(steps) == QUICK.long_steps
            for k, t in enumerate(steps):
                if m == "transition_fid" and k == 0:
                    assert t is None  # step 1 (ACTOR) has no transition
                else:
                    assert _is_triple(t), (method, m, k)
    assert "macvae_prevnet_all" not in res["meta"]["methods"]  # absent checkpoints are left out
    for method in ("real_train", "real_test", "actor"):
        for m in ("fid_test", "top1", "diversity"):
            assert _is_triple(res[f"action_segments.{method}.{m}"]), (method, m)


def test_harness_separates_real_from_untrained_generators(setup):
    _, res = setup
    real = res["action.real_test.fid_test"][0]
    assert real < res["action.actor.fid_test"][0]
    assert real < res["action.macvae.fid_test"][0]
    # real transitions are smooth; linear interpolation between unrelated untrained ACTOR poses is not
    assert res["transition.real_test.peak_jerk"][0] < res["transition.actor_interp.peak_jerk"][0]
    # the synthetic real data stands at pelvis height 0.9 with legs ~0.8 m: feet near the ground
    assert 0.0 < res["action.real_test.foot_height"][0] < 0.3


def test_checks_and_report_files(setup, tmp_path):
    _, res = setup
    assert set(res["checks"]) == {"transition_fid", "action_top1", "long_term_top1"}
    for c in res["checks"].values():
        assert c["pass"] in (True, False)
    write_report(res, tmp_path)
    md = (tmp_path / "eval.md").read_text()
    assert md.count("PASS") + md.count("FAIL") >= 3
    assert "does NOT hold" in md or "holds" in md
    loaded = json.loads((tmp_path / "eval.json").read_text())
    assert loaded["action.macvae.top1"] == pytest.approx(res["action.macvae.top1"])
    for png in ("long_term_top1", "long_term_foot_height", "transition_jerk"):
        assert (tmp_path / "eval" / f"{png}.png").stat().st_size > 5000


def test_label_walks_follow_seen_pairs():
    pairs = np.array([[0, 1], [1, 2], [2, 0], [1, 0]])
    w = label_walks(pairs, 50, 20, np.random.default_rng(0))
    seen = {tuple(p) for p in pairs.tolist()}
    assert w.shape == (50, 20)
    assert all((int(a), int(b)) in seen for row in w for a, b in zip(row[:-1], row[1:]))
    with pytest.raises(ValueError, match="no label pairs"):
        label_walks(np.zeros((0, 2)), 2, 3, np.random.default_rng(0))


def test_time_budget_keeps_at_least_two_repetitions():
    import time
    from dataclasses import replace

    s = replace(QUICK, budget_minutes=0.001)  # 0.06 s
    start = time.time() - 1.0
    assert not out_of_time(s, 0, start, 0.5)  # never before 2 repetitions
    assert out_of_time(s, 1, start, 0.5)
    assert not out_of_time(replace(QUICK, budget_minutes=0.0), 5, start, 0.5)  # no budget: never stop
    assert not out_of_time(replace(QUICK, budget_minutes=60.0), 1, start, 0.5)
