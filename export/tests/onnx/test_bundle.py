"""Bundle: manifest fields as docs/contracts.md, sha256/bytes match the files, stats validation."""

import json
import os
import shutil

import pytest
import torch

from export import paths
from export.models import Actor, ActorConfig, MACVAE, MACVAEConfig, save_checkpoint
from export.onnx import bundle
from export.onnx import onnx_export as ox


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py

REPO = str(paths.REPO)
LABELS = ["walk", "kick"]
TINY = dict(labels=LABELS, styles=["calm"], d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32)


def stats(**kw):
    base = dict(labels=LABELS, styles=["calm"], default_lengths={"walk": {"transition": 6, "action": 50},
                                                                 "kick": {"transition": 8, "action": 40}},
                pairs_seen=[{"prev": "walk", "next": "kick", "count": 3}],
                neutral_pose=bundle.standing_frame(0.9), trained_on="test")
    base.update(kw)
    return bundle.BundleStats(**base)


@pytest.fixture(scope="module")
def tiny_bundle(tmp_path_factory):
    d = tmp_path_factory.mktemp("bundle")
    torch.manual_seed(0)
    act, mac = Actor(ActorConfig(**TINY)), MACVAE(MACVAEConfig(**TINY))
    ox.export(act, str(d / "actor.onnx"))
    ox.export(mac, str(d / "macvae.onnx"))
    (d / "body.bin").write_bytes(b"MABD" + bytes(60))
    m = bundle.build_manifest("test-bundle", [(str(d / "actor.onnx"), act.config, "actor.onnx"),
                                              (str(d / "macvae.onnx"), mac.config, "macvae.onnx")],
                              stats(), str(d / "body.bin"))
    bundle.write_manifest(str(d), m)
    return d, m


def test_manifest_fields(tiny_bundle):
    d, m = tiny_bundle
    for key in ("format", "version", "id", "fps", "window", "labels", "styles", "default_lengths",
                "pairs_seen", "neutral_pose", "trained_on", "license", "attribution", "body", "models"):
        assert key in m
    assert m["format"] == "multiact-manifest" and m["version"] == 1 and m["fps"] == 20 and m["window"] == 120
    assert m["license"] == "CC BY-NC 4.0" and "arXiv:2306.08861" in m["attribution"]
    assert "Kobayashi, Liao, Inoue, Yojima, Takahashi" in m["attribution"]
    mac = next(e for e in m["models"] if e["kind"] == "macvae")
    assert [i["name"] for i in mac["inputs"]] == ox.INPUTS["macvae"]
    assert mac["inputs"][0] == {"name": "prev", "dtype": "float32", "shape": ["B", 120, 315]}
    assert mac["inputs"][1] == {"name": "prev_len", "dtype": "int64", "shape": ["B"]}
    assert mac["outputs"] == [{"name": "motion", "dtype": "float32", "shape": ["B", 120, 315]}]
    assert mac["latent"] == 16 and mac["config"]["labels"] == LABELS
    assert len(m["neutral_pose"]) == 315


def test_sha_and_bytes_match_and_tampering_is_caught(tiny_bundle, tmp_path):
    d, _ = tiny_bundle
    assert bundle.check_manifest(str(d)) == []
    copy = tmp_path / "copy"
    shutil.copytree(d, copy)
    with open(copy / "actor.onnx", "ab") as f:
        f.write(b"x")
    problems = bundle.check_manifest(str(copy))
    assert any("actor.onnx" in p and "bytes" in p for p in problems)
    assert any("sha256" in p for p in problems)


def test_stats_validation():
    with pytest.raises(ValueError, match="default_lengths lacks"):
        stats(default_lengths={"walk": {"transition": 6, "action": 50}}).validate()
    with pytest.raises(ValueError, match="neutral_pose"):
        stats(neutral_pose=[0.0] * 10).validate()
    with pytest.raises(ValueError, match="pairs_seen"):
        stats(pairs_seen=[{"prev": "walk", "next": "jump", "count": 1}]).validate()


def test_labels_must_match_models(tiny_bundle, tmp_path):
    d, _ = tiny_bundle
    cfg = ActorConfig(labels=["walk", "run"], d_model=16, n_heads=2)
    with pytest.raises(ValueError, match="labels"):
        bundle.build_manifest("x", [(str(d / "actor.onnx"), cfg, "actor.onnx")], stats(), str(d / "body.bin"))
    with pytest.raises(FileNotFoundError, match="body"):
        bundle.build_manifest("x", [], stats(), str(tmp_path / "none.bin"))


def test_standing_frame_is_upright_facing_minus_y():
    from export.geometry import frame as frame_mod
    r = frame_mod.global_rotation(torch.tensor(bundle.standing_frame(0.9)))
    assert torch.allclose(r @ torch.tensor([0.0, 1.0, 0.0]), torch.tensor([0.0, 0.0, 1.0]), atol=1e-6)  # up
    assert torch.allclose(r @ torch.tensor([0.0, 0.0, 1.0]), torch.tensor([0.0, -1.0, 0.0]), atol=1e-6)  # face


@pytest.mark.skipif(not os.path.exists(os.path.join(REPO, "public", "models", "manifest.json")),
                    reason="no bundled models yet")
def test_bundled_manifest_matches_files():
    d = os.path.join(REPO, "public", "models")
    assert bundle.check_manifest(d) == []
    with open(os.path.join(d, "manifest.json")) as f:
        m = json.load(f)
    total = sum(e["bytes"] for e in m["models"])
    assert total <= 10 * 1024 * 1024


def test_pairs_seen_say_real_or_synthetic():
    from export.onnx.bundle import pairs_seen
    p = pairs_seen({"stand|bow": 5, "walk|walk": 2}, {"bow|walk": 3, "stand|bow": 1})
    by = {(x["prev"], x["next"]): x for x in p}
    assert by[("stand", "bow")] == {"prev": "stand", "next": "bow", "count": 6, "real": 5, "synthetic": 1}
    assert by[("bow", "walk")]["real"] == 0 and by[("bow", "walk")]["synthetic"] == 3
    assert by[("walk", "walk")]["synthetic"] == 0


def test_replace_model_swaps_one_model_and_keeps_the_rest(tiny_bundle, tmp_path):
    d, m = tiny_bundle
    copy = tmp_path / "swap"
    shutil.copytree(d, copy)
    mac_bytes = (copy / "macvae.onnx").read_bytes()
    old_actor = next(e for e in m["models"] if e["kind"] == "actor")
    torch.manual_seed(1)
    ckpt = tmp_path / "actor.pt"
    save_checkpoint(str(ckpt), Actor(ActorConfig(**TINY, foot_contact=True)), {"data": {"train_examples": 77}})
    fixtures = tmp_path / "fixtures"
    fixtures.mkdir()
    new = bundle.replace_model(str(copy), "actor", str(ckpt), str(fixtures))
    assert bundle.check_manifest(str(copy)) == []
    assert (copy / "macvae.onnx").read_bytes() == mac_bytes
    actor = next(e for e in new["models"] if e["kind"] == "actor")
    assert actor["sha256"] != old_actor["sha256"] and actor["config"]["foot_contact"] is True
    assert next(e for e in new["models"] if e["kind"] == "macvae") == next(e for e in m["models"] if e["kind"] == "macvae")
    assert {k: v for k, v in new.items() if k != "models"} == {k: v for k, v in m.items() if k != "models"}
    assert (fixtures / "actor_step.json").is_file()
    # a checkpoint of the wrong kind or with other labels is refused, and the bundle is left as it was
    wrong = tmp_path / "wrong.pt"
    save_checkpoint(str(wrong), Actor(ActorConfig(**{**TINY, "labels": ["walk", "run"]})))
    with pytest.raises(ValueError, match="labels/styles differ"):
        bundle.replace_model(str(copy), "actor", str(wrong), None)
    with pytest.raises(ValueError, match="expected macvae"):
        bundle.replace_model(str(copy), "macvae", str(ckpt), None)
    assert bundle.check_manifest(str(copy)) == [] and json.loads((copy / "manifest.json").read_text()) == new


def test_replace_model_updates_the_count_in_trained_on(tiny_bundle, tmp_path):
    d, _ = tiny_bundle
    copy = tmp_path / "swap2"
    shutil.copytree(d, copy)
    mpath = copy / "manifest.json"
    man = json.loads(mpath.read_text())
    man["trained_on"] = "data: MACVAE on 5550 training windows [S_p, T, S_c], ACTOR on 5130 single-action training crops"
    bundle.write_manifest(str(copy), man)
    ckpt = tmp_path / "a.pt"
    save_checkpoint(str(ckpt), Actor(ActorConfig(**TINY)), {"data": {"train_examples": 4321}})
    new = bundle.replace_model(str(copy), "actor", str(ckpt), None)
    assert new["trained_on"] == "data: MACVAE on 5550 training windows [S_p, T, S_c], ACTOR on 4321 single-action training crops"
