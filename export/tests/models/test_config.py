"""The config base: MACVAEConfig and ActorConfig share ModelConfig's fields and checks, and the configs
the bundled runs were trained with (recorded in public/models/manifest.json) still rebuild both."""

import json
from dataclasses import fields

import pytest
import torch

from export import paths
from export.models import (MACVAE, Actor, ActorConfig, MACVAEConfig, build_model, config_from_dict, load_checkpoint,
                           save_checkpoint)
from export.models.config import ModelConfig

BASE = [f.name for f in fields(ModelConfig)]


@pytest.fixture(scope="module")
def bundled() -> dict[str, dict]:
    """kind -> the manifest entry; its `config` is the trained checkpoint's config.to_dict()."""
    manifest = json.loads((paths.MODELS / "manifest.json").read_text())
    return {e["kind"]: e for e in manifest["models"]}


@pytest.mark.parametrize("cls", [MACVAEConfig, ActorConfig])
def test_both_configs_start_with_the_shared_fields(cls):
    names = [f.name for f in fields(cls)]
    assert issubclass(cls, ModelConfig) and len(BASE) == 12
    assert names[:12] == BASE and names[-1] == "kind"
    assert {f.name: f.default for f in fields(cls)[:12]} == {f.name: f.default for f in fields(ModelConfig)}


@pytest.mark.parametrize("kind,cls", [("macvae", MACVAEConfig), ("actor", ActorConfig)])
def test_the_bundled_runs_configs_rebuild(bundled, kind, cls):
    saved = bundled[kind]["config"]
    config = config_from_dict(saved)
    assert type(config) is cls and config.kind == kind
    assert config.to_dict() == saved and list(config.to_dict()) == list(saved)  # same keys, same order
    assert config.latent == bundled[kind]["latent"] and tuple(saved["labels"]) == config.labels
    inputs = {i["name"]: i["shape"] for i in bundled[kind]["inputs"]}
    assert inputs["z_p" if kind == "macvae" else "z"] == ["B", config.latent]
    assert isinstance(build_model(config), MACVAE if kind == "macvae" else Actor)


def test_a_checkpoint_with_the_bundled_config_loads(bundled, tmp_path, one_thread):
    """A checkpoint holds {kind, config dict, model}: one written with the trained runs' config loads into
    the same model (what runs/<name>/ckpt.pt of the bundle hold)."""
    for kind, entry in bundled.items():
        torch.manual_seed(0)
        model = build_model(config_from_dict(entry["config"]))
        save_checkpoint(str(tmp_path / f"{kind}.pt"), model)
        state = torch.load(tmp_path / f"{kind}.pt", weights_only=False)
        assert state["kind"] == kind and state["config"] == entry["config"]
        again, config = load_checkpoint(str(tmp_path / f"{kind}.pt"))
        assert config.to_dict() == entry["config"]
        for (k, a), (k2, b) in zip(model.state_dict().items(), again.state_dict().items()):
            assert k == k2 and torch.equal(a, b)


@pytest.mark.parametrize("cls", [MACVAEConfig, ActorConfig])
def test_the_shared_checks_hold_for_both(cls):
    name = cls.__name__
    for bad, why in ((dict(labels=()), "labels must not be empty"),
                     (dict(labels=("a",), use_style=True), "use_style needs a non-empty styles list"),
                     (dict(labels=("a",), d_model=30, n_heads=4), "d_model 30 must be a multiple of"),
                     (dict(labels=("a",), frame_dim=312), "frame_dim must be 315")):
        with pytest.raises(ValueError, match=f"{name}: {why}"):
            cls(**bad)
    with pytest.raises(ValueError, match=f"{name}.from_dict: unknown keys"):
        cls.from_dict({"labels": ["a"], "depth": 3})
    other = "actor" if cls is MACVAEConfig else "macvae"
    with pytest.raises(ValueError, match=f"{name}.from_dict: kind must be"):
        cls.from_dict({"labels": ["a"], "kind": other})
    assert cls(labels=["a", "b"]).labels == ("a", "b")  # lists become tuples


def test_each_model_keeps_its_own_rules():
    ActorConfig(labels=("a",), d_model=6, n_heads=2)  # ACTOR: even is enough
    with pytest.raises(ValueError, match="multiple of 4"):
        MACVAEConfig(labels=("a",), d_model=6, n_heads=2)  # the layered encoding needs 4
    with pytest.raises(ValueError, match="canon"):
        MACVAEConfig(labels=("a",), canon="yaw")
    assert MACVAEConfig(labels=("a",), prevnet_frames="all").prevnet_len == 120
