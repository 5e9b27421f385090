import json
import math

import numpy as np
import pytest
import torch

from export.evaluation.boundaries import Context, out_of_time
from export.evaluation.eval_data import EvalData, Windows
from export.evaluation.evaluate import run
from export.evaluation.label_fidelity import requested_labels
from export.evaluation.long_term import change_every_step
from export.evaluation.recognizer import ActionRecognizer, RecognizerConfig
from export.evaluation.report import write_report
from export.evaluation.settings import QUICK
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
    lp, lt, lc = 30, 10, 40
    frames = np.zeros((n, 120, 315), np.float32)
    pa, a = g.integers(0, 3, n), g.integers(0, 3, n)
    for i in range(n):
        h = g.uniform(-3, 3)
        prev = _motion(int(pa[i]), lp + lt // 2, g, h)
        cur = _motion(int(a[i]), lc + lt - lt // 2, g, h)
        cur[:, 312:314] += prev[-1, 312:314] - cur[0, 312:314]
        frames[i, :lp + lt + lc] = np.concatenate([prev, cur])
    full = lambda v: np.full(n, v, np.int64)
    boundary = np.arange(n) // 2  # two crops of every boundary
    return Windows(frames, full(lp), full(lt), full(lc), pa, a, full(0), boundary=boundary)


def _freeze(frames, step_starts, trans_lens, rest_joints, parents, options):
    """A post-process that freezes everything generated at the last frame before it (a constructed failure)."""
    out = frames.copy()
    out[step_starts[1]:] = frames[step_starts[1] - 1]
    options.setdefault("calls", []).append(len(step_starts))
    return out


CALLS: list = []


def _freeze_counting(frames, step_starts, trans_lens, rest_joints, parents, options):
    CALLS.append(len(step_starts))
    return _freeze(frames, step_starts, trans_lens, rest_joints, parents, {})


@pytest.fixture(scope="module")
def setup():
    torch.manual_seed(0)
    g = np.random.default_rng(0)
    wins = {"train": _windows(30, g), "val": _windows(12, g), "test": _windows(24, g)}
    segs = {(k, False): [w.part(i, "curr") for i in range(len(w))] for k, w in wins.items()}
    seg_labels = {(k, False): w.action for k, w in wins.items()}
    seqs = {"test": [(wins["test"].part(i, "all"), [35]) for i in range(0, 24, 2)]}  # two motions met at 35
    data = EvalData(LABELS, _rest(), list(PARENTS), wins, segs, seg_labels, sequences=seqs)
    rec = ActionRecognizer(RecognizerConfig(labels=LABELS, hidden=16, layers=1)).eval()
    mcfg = dict(labels=tuple(LABELS), d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32)
    models = {"actor": Actor(ActorConfig(labels=tuple(LABELS), d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32)).eval(),
              "macvae": MACVAE(MACVAEConfig(**mcfg)).eval(),
              "macvae_zero_canon": MACVAE(MACVAEConfig(**mcfg, canon="zero")).eval()}
    res = run(data, rec, models, QUICK, log=lambda m: None, post={"macvae+finish": _freeze_counting})
    return data, res


def _is_triple(t) -> bool:
    return isinstance(t, list) and len(t) == 3 and t[1] - 1e-9 <= t[0] <= t[2] + 1e-9


METHODS = ("macvae", "macvae+finish", "macvae_zero_canon", "actor_interp", "hold", "inertialized")


def test_every_metric_is_a_triple_with_the_expected_keys(setup):
    _, res = setup
    assert res["meta"]["methods"] == list(METHODS)  # absent checkpoints (prevnet_all, shared_latent) left out
    for m in METHODS + ("real_test",):
        for k in ("jump_cm", "velocity_mismatch", "freeze_ratio"):
            assert _is_triple(res[f"seam.{m}.{k}"]), (m, k)
        assert _is_triple(res[f"transition.{m}.peak_jerk"]) and _is_triple(res[f"transition.{m}.auj"]), m
    for m in METHODS:
        assert _is_triple(res[f"transition.{m}.fid"]) and _is_triple(res[f"action.{m}.fid"]), m
        assert _is_triple(res[f"label_change.{m}.top1"]), m
        assert any(k.startswith(f"per_label.{m}.") for k in res), m
    assert _is_triple(res["transition.real_in_clip.peak_jerk"]) and _is_triple(res["transition.real_in_clip.auj"])
    assert _is_triple(res["fid_floor.transition"]) and _is_triple(res["fid_floor.action"])
    for m in ("macvae", "macvae+finish", "macvae_zero_canon", "actor_interp", "inertialized"):
        for k in ("foot_height", "penetration", "top1"):
            steps = res[f"long_term.{m}.{k}"]
            assert len(steps) == QUICK.long_steps and all(_is_triple(t) for t in steps), (m, k)
        # untrained models rarely plant a foot: a step without contacts has no skate (None)
        assert len(res[f"long_term.{m}.skate"]) == QUICK.long_steps
        assert res[f"long_term.{m}.jump_cm"][0] is None  # step 1 (ACTOR) has no seam
        for k, (j, r, q) in enumerate(zip(res[f"long_term.{m}.jump_cm"][1:], res[f"long_term.{m}.jump_real_matched"][1:],
                                          res[f"long_term.{m}.jump_ratio"][1:])):
            assert r[0] > 0 and j[0] / r[0] == pytest.approx(q[0], rel=0.5), (m, k)  # a ratio of means vs a mean of ratios
    assert "long_term.hold.top1" not in res


def test_constructed_failures_read_as_failures(setup):
    _, res = setup
    # hold: no jump, then nothing moves; the frozen post-process likewise
    for m in ("hold", "macvae+finish"):
        assert res[f"seam.{m}.jump_cm"][0] == 0.0 and res[f"seam.{m}.freeze_ratio"][0] == 0.0, m
    # the real continuation of the same S_p (in-clip at the seam) matches its matched-speed reference
    assert 0.5 < res["seam.real_test.jump_ratio"][0] < 2.0
    assert res["seam.macvae.jump_cm"][0] > 2 * res["seam.real_test.jump_cm"][0]  # an untrained MACVAE pops
    # real motion that ignores S_p: the seam sees it (the transition FID, scoring T alone, need not)
    assert res["seam.control_random_train.jump_cm"][0] > 2 * res["seam.real_test.jump_cm"][0]
    assert _is_triple(res["transition.control_true_slerp.fid"])
    # the post-process ran on the triples (2 steps) and on the long-term motions (one step start per step)
    assert 2 in CALLS and QUICK.long_steps in CALLS


def test_checks_and_report_files(setup, tmp_path):
    _, res = setup
    assert set(res["checks"]) == {"seam_jump", "freeze", "label_change", "feet_step_last"}
    write_report(res, tmp_path)
    md = (tmp_path / "eval.md").read_text()
    assert "floor" in md and ("holds" in md or "does NOT hold" in md or "within noise" in md)
    loaded = json.loads((tmp_path / "eval.json").read_text())
    assert loaded["seam.macvae.jump_cm"] == pytest.approx(res["seam.macvae.jump_cm"])
    for png in ("long_term_top1", "long_term_foot_height", "long_term_skate_ratio", "transition_jerk"):
        assert (tmp_path / "eval" / f"{png}.png").stat().st_size > 5000


def test_requested_labels_and_long_term_sequences_always_change_label():
    rng = np.random.default_rng(0)
    prev = rng.integers(0, 5, 2000)
    req = requested_labels(prev, 5, rng)
    assert (req != prev).all() and set(req.tolist()) == set(range(5))
    seq = change_every_step(100, 20, 4, rng)
    assert (seq[:, 1:] != seq[:, :-1]).all() and set(seq.ravel().tolist()) == set(range(4))


def test_time_budget_keeps_at_least_two_repetitions():
    import time
    ctx = Context(None, None, None, None, 20.0, None, None, 5, budget_s=0.06, started=time.time() - 1.0)
    start = time.time() - 1.0
    assert not out_of_time(ctx, 0, start, 0.5)  # never before 2 repetitions
    assert out_of_time(ctx, 1, start, 0.5)
    ctx.budget_s = 0.0
    assert not out_of_time(ctx, 5, start, 0.5)  # no budget: never stop
    ctx.budget_s, ctx.started = 3600.0, time.time()
    assert not out_of_time(ctx, 1, time.time() - 1.0, 0.5)


def test_the_finishing_pass_plugs_into_the_hook(setup):
    from export.evaluation.methods import Generators, find_finishing, finish_triple
    data, _ = setup
    finish = find_finishing(sole_y=float(data.rest_joints[:, 1].min()))
    assert finish is not None  # export/finishing exists
    w = data.windows["test"]
    triple = (w.part(0, "prev"), w.part(0, "trans"), w.part(0, "curr"))
    out = finish_triple(finish, triple, Generators({}, data.rest_joints, list(data.parents)))
    assert [len(x) for x in out] == [len(x) for x in triple] and np.isfinite(np.concatenate(out)).all()
