"""export/evaluation/variants.py end to end on a tiny bundle (small untrained ONNX pair + manifest) and tiny
synthetic evaluation data: documented JSON keys and triples, fp32 against itself is kept, a corrupted
copy is not."""

import json
import math

import numpy as np
import onnx
import pytest
import torch
from onnx import numpy_helper

from export.evaluation import variants as ev
from export.evaluation.eval_data import EvalData, Windows
from export.evaluation.recognizer import ActionRecognizer, RecognizerConfig
from export.geometry import frame as frame_mod
from export.geometry import rotations as rot
from export.geometry.skeleton import PARENTS
from export.models import Actor, ActorConfig, MACVAE, MACVAEConfig
from export.onnx import bundle
from export.onnx import onnx_export as ox

LABELS = ["walk", "kick", "wave"]
STYLES = ["calm", "angry"]


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def _rest() -> np.ndarray:
    g = np.random.default_rng(0)
    off = g.normal(0, 0.08, size=(52, 3)) + np.array([0.0, 0.1, 0.0])
    rest = np.zeros((52, 3))
    for j in range(1, 52):
        rest[j] = rest[PARENTS[j]] + off[j]
    return rest.astype(np.float32)


def _windows(n: int, g: np.random.Generator) -> Windows:
    lp, lt, lc = 30, 6, 40
    length = lp + lt + lc
    t = np.arange(length) / 20.0
    frames = np.zeros((n, 120, 315), np.float32)
    pa, a = g.integers(0, 3, n), g.integers(0, 3, n)
    for i in range(n):
        aa = np.zeros((length, 52, 3))
        aa[:, 1:22] = g.normal(0, 0.05, size=(1, 21, 3))
        aa[lp:, 17, 2] = (a[i] + 1) * 0.4 * np.sin(2 * math.pi * (a[i] + 1) * t[lp:])
        r = rot.axis_angle_to_matrix(torch.from_numpy(aa))
        r[:, 0] = rot.rot_z(torch.tensor(g.uniform(-3, 3), dtype=torch.float64)) @ r[:, 0]
        trans = np.array([0.0, 0.0, 0.9]) + 0.5 * t[:, None] * np.array([1.0, 0.0, 0.0])
        frames[i, :length] = frame_mod.pack(r, torch.from_numpy(trans)).numpy()
    full = lambda v: np.full(n, v, np.int64)  # noqa: E731
    return Windows(frames, full(lp), full(lt), full(lc), pa, a, g.integers(0, 2, n).astype(np.int64))


def _corrupt(src: str, dst: str) -> str:
    """Every float weight matrix with noise of its own scale added: a broken 'variant'."""
    model = onnx.load(src)
    g = np.random.default_rng(0)
    for init in model.graph.initializer:
        if init.data_type == onnx.TensorProto.FLOAT and len(init.dims) == 2:
            w = numpy_helper.to_array(init)
            init.CopyFrom(numpy_helper.from_array(
                (w + g.standard_normal(w.shape) * (3 * w.std() + 0.1)).astype(np.float32), init.name))
    onnx.save(model, dst)
    return dst


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    d = tmp_path_factory.mktemp("bundle")
    torch.manual_seed(0)
    common = dict(labels=LABELS, styles=STYLES, use_style=True, d_model=16, n_heads=2, enc_layers=1,
                  dec_layers=1, ff=32)
    act, mac = Actor(ActorConfig(**common)).eval(), MACVAE(MACVAEConfig(**common)).eval()
    with torch.no_grad():  # out of the zero-init output heads: outputs that depend on the weights
        for p in list(act.parameters()) + list(mac.parameters()):
            p.add_(torch.randn_like(p) * 0.05)
    ox.export(act, str(d / "actor.onnx"))
    ox.export(mac, str(d / "macvae.onnx"))
    (d / "body.bin").write_bytes(b"MABD" + bytes(60))
    stats = bundle.BundleStats(LABELS, STYLES, {k: {"transition": 6, "action": 40} for k in LABELS}, [],
                               bundle.standing_frame(0.9), "test")
    bundle.write_manifest(str(d), bundle.build_manifest(
        "test", [(str(d / "actor.onnx"), act.config, "actor.onnx"), (str(d / "macvae.onnx"), mac.config,
                                                                     "macvae.onnx")], stats, str(d / "body.bin")))
    g = np.random.default_rng(0)
    wins = {"train": _windows(24, g), "val": _windows(6, g), "test": _windows(24, g)}
    gen = torch.Generator().manual_seed(1)
    for w in wins.values():  # real S_c = the fp32 ACTOR's own samples: its FID is sampling noise only
        n, lc = len(w), torch.from_numpy(w.curr_len)
        with torch.no_grad():
            out = act.generate(torch.from_numpy(w.action), torch.from_numpy(w.style), lc,
                               torch.randn(n, act.config.latent, generator=gen)).numpy()
        for i in range(n):
            s = int(w.prev_len[i] + w.trans_len[i])
            w.frames[i, s:s + int(lc[i])] = out[i, :int(lc[i])]
    data = EvalData(LABELS, _rest(), list(PARENTS), wins, source="synthetic")
    rec = ActionRecognizer(RecognizerConfig(labels=LABELS, hidden=16, layers=1, feature_dim=8)).eval()
    with torch.no_grad():  # an untrained recognizer whose features do move with the motion
        for w in (rec.gru.weight_ih_l0, rec.feature.weight, rec.classify.weight):
            w.mul_(5.0)
    extra = {k: {"fp32_copy": str(d / f"{k}.onnx"),
                 "corrupt": _corrupt(str(d / f"{k}.onnx"), str(d / f"{k}.corrupt.onnx"))} for k in ev.MODELS}
    settings = ev.Settings(reps=3, cap_per_label=8)
    res = ev.run_bundle(d, data, rec, settings, tmp_path_factory.mktemp("cache"), log=lambda m: None, extra=extra)
    return d, data, rec, res


def _triple(t) -> bool:
    return isinstance(t, list) and len(t) == 3 and all(np.isfinite(t)) and t[1] - 1e-9 <= t[0] <= t[2] + 1e-9


def test_json_has_the_documented_keys_and_triples(setup):
    *_, res = setup
    assert set(res) == {"macvae", "actor", "meta"}
    for kind in ev.MODELS:
        assert {"fp32", "fp16", "int8"} <= set(res[kind])
        for name, row in res[kind].items():
            for k in ("fid_test", "fid_train", "top1"):
                assert _triple(row[k]), (kind, name, k)
            assert isinstance(row["bytes"], int) and row["bytes"] > 0
            assert row["max_abs_dev"] >= 0.0 and isinstance(row["kept"], bool)
        assert res[kind]["fp32"]["max_abs_dev"] == 0.0 and res[kind]["fp32"]["kept"]
        assert res[kind]["fp16"]["bytes"] < res[kind]["fp32"]["bytes"]
        assert 0.0 < res[kind]["fp16"]["max_abs_dev"] < 0.05
    json.dumps(res)


def test_fp32_against_itself_is_kept_and_a_corrupted_copy_is_not(setup):
    *_, res = setup
    for kind in ev.MODELS:
        assert res[kind]["fp32_copy"]["fid_test"] == res[kind]["fp32"]["fid_test"]
        assert res[kind]["fp32_copy"]["kept"], kind
        assert res[kind]["corrupt"]["max_abs_dev"] > 0.1, kind
        assert not res[kind]["corrupt"]["kept"], (kind, res[kind]["corrupt"], res[kind]["fp32"])
        lo, hi = res[kind]["fp32"]["fid_test"][1:]  # dropped on FID, not only on a top-1 flip
        assert not lo <= res[kind]["corrupt"]["fid_test"][0] <= hi, kind
        assert res[kind]["fp16"]["kept"], kind  # 1e-3 weight rounding changes no metric materially


def test_decision_rule():
    ref = {"fid_test": [10.0, 9.0, 11.0], "top1": [0.5, 0.4, 0.6]}
    assert ev.decide(ref, {"fid_test": [11.0, 0, 0], "top1": [0.4, 0, 0]})
    assert not ev.decide(ref, {"fid_test": [11.1, 0, 0], "top1": [0.5, 0, 0]})
    assert not ev.decide(ref, {"fid_test": [10.0, 0, 0], "top1": [0.39, 0, 0]})


def test_cli_quick_writes_the_reports(setup, tmp_path, monkeypatch):
    d, data, rec, _ = setup
    monkeypatch.setattr(ev, "load_eval_data", lambda corpus: data)
    monkeypatch.setattr(ev, "load_recognizer", lambda path: (rec, rec.config))
    ev.main(["--bundle", str(d), "--quick", "--out", str(tmp_path), "--cache", str(tmp_path / "cache")])
    res = json.loads((tmp_path / "variants.json").read_text())
    assert res["meta"]["settings"]["reps"] == 2 and res["meta"]["settings"]["quick"]
    assert set(res["macvae"]) == {"fp32", "fp16", "int8"}
    md = (tmp_path / "variants.md").read_text()
    assert "python -m export variants" in md and "| fp16 |" in md and "## actor" in md
