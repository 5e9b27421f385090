"""export/official/convert.py end to end on a synthetic official-layout checkpoint: onnxruntime's
output equals the replica's official-style forward, the manifest is complete, bad inputs are named."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import onnx
import pytest
import torch
from scipy.spatial.transform import Rotation

from export.official import babel, checkpoint, convert, manifest, onnx_export, synthetic
from export.official.reference import reference_motion
from export.official.replica import OfficialConfig
from export.official.wrapper import INPUT_NAMES, MacvaeWrapper

REPO = Path(__file__).resolve().parents[3]
CFG = synthetic.SMALL
W = 120


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    root = tmp_path_factory.mktemp("official")
    ckpt, release, _ = synthetic.write_all(root, small=True, seed=9)
    out = root / "model"
    doc = convert.convert(ckpt, release, out, infer_shapes=True, nhead=CFG["nhead"], log=lambda *_: None)
    cvae, _ = checkpoint.load_model(ckpt, None, CFG["nhead"])
    return {"root": root, "ckpt": ckpt, "release": release, "out": out, "doc": doc, "cvae": cvae}


def _random_step(batch: int, seed: int, num_labels: int, latent: int = CFG["embed_dim"]):
    rng = np.random.default_rng(seed)
    rv = rng.normal(size=(batch, W, 52, 3))
    rv *= rng.uniform(0, 3.1, size=rv.shape[:-1] + (1,)) / np.linalg.norm(rv, axis=-1, keepdims=True)
    mats = Rotation.from_rotvec(rv.reshape(-1, 3)).as_matrix()
    six = np.concatenate((mats[:, 0], mats[:, 1]), axis=1).reshape(batch, W, 312)
    trans = rng.normal(size=(batch, W, 3))
    lp = rng.integers(4, 70, size=batch)
    lt = rng.integers(0, 15, size=batch)
    lc = np.array([rng.integers(1, W - a - b + 1) for a, b in zip(lp, lt)])
    keep = (np.arange(W)[None] < lp[:, None])[..., None]
    feeds = {"prev": (np.concatenate((six, trans), 2) * keep).astype(np.float32), "prev_len": lp, "trans_len": lt,
             "curr_len": lc, "action": rng.integers(0, num_labels, size=batch), "style": rng.integers(0, 5, size=batch),
             "z_p": rng.normal(size=(batch, latent)).astype(np.float32),
             "z_c": rng.normal(size=(batch, latent)).astype(np.float32)}
    feeds = {k: v.astype(np.int64) if v.dtype.kind == "i" else v for k, v in feeds.items()}
    return feeds, torch.from_numpy(rv.reshape(batch, W, 156)).float(), torch.from_numpy(trans).float()


@pytest.mark.parametrize("batch,seed", [(1, 0), (1, 1), (2, 2), (2, 3)])
def test_onnxruntime_matches_replica(converted, batch, seed):
    label_ids = converted["doc"]["models"][0]["config"]["label_ids"]
    feeds, aa, trans = _random_step(batch, seed, len(label_ids))
    got = onnx_export.run_onnx(converted["out"] / "macvae.onnx", feeds)
    lengths = torch.from_numpy(np.stack([feeds["prev_len"], feeds["trans_len"], feeds["curr_len"]], 1))
    want = reference_motion(converted["cvae"], label_ids, aa, trans, lengths, torch.from_numpy(feeds["action"]),
                            torch.from_numpy(feeds["z_p"]), torch.from_numpy(feeds["z_c"]))
    assert got.shape == (batch, W, 315)
    np.testing.assert_allclose(got, want, atol=1e-4)


def test_graph_interface(converted):
    model = onnx.load(str(converted["out"] / "macvae.onnx"))
    assert max(o.version for o in model.opset_import if o.domain in ("", "ai.onnx")) >= 17
    names = [i.name for i in model.graph.input]
    assert names == ["prev", "prev_len", "trans_len", "curr_len", "action", "style", "z_p", "z_c"]
    assert [o.name for o in model.graph.output] == ["motion"]
    dims = [d.dim_param or d.dim_value for d in model.graph.input[0].type.tensor_type.shape.dim]
    assert isinstance(dims[0], str) and dims[1:] == [120, 315]


def test_manifest(converted):
    doc = json.loads((converted["out"] / "manifest.json").read_text())
    rel = babel.read_release(converted["release"])
    assert doc["format"] == "multiact-manifest" and doc["fps"] == 20 and doc["window"] == 120
    assert doc["labels"] == rel.used and len(doc["labels"]) == 53 and doc["styles"] == []
    assert doc["default_lengths"] == babel.default_lengths(rel)[0]
    assert doc["body"] is None and "SMPL-H" in doc["license"] and "MIT" in doc["license"]
    pose = doc["neutral_pose"]
    assert len(pose) == 315 and pose[:6] == [1, 0, 0, 0, 0, -1] and pose[6:312] == [1, 0, 0, 0, 1, 0] * 51
    m = doc["models"][0]
    assert m["kind"] == "macvae" and m["latent"] == CFG["embed_dim"] and "input_rotation" in m
    assert (m["sha256"], m["bytes"]) == manifest.file_digest(converted["out"] / m["file"])
    assert m["config"]["label_ids"] == rel.used_ids
    assert [i["name"] for i in m["inputs"]] == ["prev", "prev_len", "trans_len", "curr_len", "action", "style", "z_p", "z_c"]


def test_smplh_translation_puts_the_soles_on_the_floor(tmp_path):
    rng = np.random.default_rng(0)
    v = rng.uniform(-0.3, 0.3, size=(50, 3))
    v[:, 1] = rng.uniform(-1.2, 0.5, size=50)
    jreg = np.zeros((52, 50))
    jreg[0, :5] = 0.2
    np.savez(tmp_path / "smplh.npz", v_template=v, J_regressor=jreg)
    x = np.array(manifest.smplh_translation(tmp_path / "smplh.npz"))
    r0 = Rotation.from_euler("x", 90, degrees=True).as_matrix()
    j0 = jreg[0] @ v
    world = (v - j0) @ r0.T + j0 + x
    assert abs(world[:, 2].min()) < 1e-12
    np.testing.assert_allclose((j0 + x)[:2], 0, atol=1e-12)


def _cli_error(*args):
    with pytest.raises(SystemExit) as e:
        convert.main(list(args))
    return str(e.value)


def test_cli_errors_name_the_fault(converted, tmp_path):
    rel, out = str(converted["release"]), str(tmp_path / "o")
    assert "is not a file" in _cli_error("--ckpt", str(tmp_path / "nope.pkl"), "--release", rel, "--out", out)
    junk = tmp_path / "junk.pkl"
    junk.write_bytes(b"junk")
    assert "not a PyTorch checkpoint" in _cli_error("--ckpt", str(junk), "--release", rel, "--out", out)
    torch.save({"module.priornet.mean_actions.weight": torch.zeros(64, 32)}, tmp_path / "part.pkl")
    msg = _cli_error("--ckpt", str(tmp_path / "part.pkl"), "--release", rel, "--out", out)
    assert "missing keys: priornet.logvar_actions.weight" in msg
    msg = _cli_error("--ckpt", str(converted["ckpt"]), "--release", rel, "--out", out)  # official shapes expected
    assert "wrong shapes" in msg and "(expected (512,))" in msg
    assert "babel_label.py not found" in _cli_error("--ckpt", str(converted["ckpt"]), "--release", str(tmp_path), "--out", out)


def test_body_entry_reads_the_asset_header(tmp_path):
    head = json.dumps({"format": "multiact-body", "license": "CC0-1.0"}).encode()
    head += b" " * (-len(head) % 4)
    body = tmp_path / "body.bin"
    body.write_bytes(b"MABD" + (1).to_bytes(4, "little") + len(head).to_bytes(4, "little") + head + b"\0" * 8)
    (tmp_path / "out").mkdir()
    entry = convert.body_entry(body, tmp_path / "out")
    assert entry["license"] == "CC0-1.0" and entry["bytes"] == body.stat().st_size
    (tmp_path / "bad.bin").write_bytes(b"nope")
    with pytest.raises(SystemExit, match="not a body.bin"):
        convert.body_entry(tmp_path / "bad.bin", tmp_path / "out")


def test_committed_fixture_runs():
    fx = json.loads((REPO / "tests" / "fixtures" / "official_step.json").read_text())
    folder = REPO / "tests" / "fixtures" / "official"
    doc = json.loads((folder / "manifest.json").read_text())
    m = doc["models"][0]
    assert (m["sha256"], m["bytes"]) == manifest.file_digest(folder / m["file"])
    inp, d = fx["inputs"], fx["latent"]
    prev = np.zeros((1, fx["window"], 315), np.float32)
    prev[0, : inp["prev_len"]] = np.array(inp["prev_frames"], np.float32)
    feeds = {"prev": prev, **{k: np.array([inp[k]], np.int64) for k in ("prev_len", "trans_len", "curr_len", "action", "style")},
             "z_p": np.array([inp["z_p"]], np.float32).reshape(1, d), "z_c": np.array([inp["z_c"]], np.float32).reshape(1, d)}
    got = onnx_export.run_onnx(folder / m["file"], feeds)[0]
    n = inp["trans_len"] + inp["curr_len"]
    np.testing.assert_allclose(got[:n], np.array(fx["expected"]["motion_frames"]), atol=fx["tolerance"])
    assert np.all(got[n:] == 0)


def _official_size(tmp_path):
    cfg = dict(synthetic.OFFICIAL, num_labels=200)  # label count shrunk: only the embedding rows change
    synthetic.write_release(tmp_path / "release", cfg["num_labels"], seed=1)
    torch.save(synthetic.random_state_dict(seed=1, **cfg), tmp_path / "last.pkl")
    return cfg


def test_full_official_size_loads_strictly_and_wraps(tmp_path):
    """d = 512, 4 heads, 8 + 8 layers, FF 2048: strict load with the official config; the wrapper
    (what is exported) equals the official-style forward in PyTorch."""
    cfg = _official_size(tmp_path)
    cvae, info = checkpoint.load_model(tmp_path / "last.pkl", OfficialConfig(num_labels=cfg["num_labels"]))
    assert info["tensors"] == len(synthetic.official_layout(**cfg))
    label_ids = babel.read_release(tmp_path / "release").used_ids
    feeds, aa, trans = _random_step(2, 5, len(label_ids), latent=512)
    with torch.no_grad():
        got = MacvaeWrapper(cvae, label_ids)(*(torch.from_numpy(feeds[n]) for n in INPUT_NAMES)).numpy()
    lengths = torch.from_numpy(np.stack([feeds["prev_len"], feeds["trans_len"], feeds["curr_len"]], 1))
    want = reference_motion(cvae, label_ids, aa, trans, lengths, torch.from_numpy(feeds["action"]),
                            torch.from_numpy(feeds["z_p"]), torch.from_numpy(feeds["z_c"]))
    np.testing.assert_allclose(got, want, atol=1e-4)


@pytest.mark.skipif(not os.environ.get("OFFICIAL_FULL_ONNX"), reason="about 110 s here; set OFFICIAL_FULL_ONNX=1")
def test_full_official_size_onnx(tmp_path):
    """The whole conversion at the official size (opt-in: over the 60 s test budget on this machine)."""
    t0 = time.time()
    _official_size(tmp_path)
    doc = convert.convert(tmp_path / "last.pkl", tmp_path / "release", tmp_path / "model", log=lambda *_: None)
    par = doc["models"][0]["config"]["parity"]
    assert par["batch1"] < 1e-4 and par["batch2"] < 1e-4
    print(f"full official size: {time.time() - t0:.1f} s, parity {par}")
