"""ONNX export: PyTorch vs onnxruntime parity (batch 1 and 3), I/O names, no large constants, fixtures."""

import json

import numpy as np
import onnx
import pytest
import torch

from export.models import MACVAE, Actor, ActorConfig, MACVAEConfig
from export.onnx import onnx_export as ox


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py

LABELS = ("walk", "kick", "wave")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("onnx")
    torch.manual_seed(0)
    common = dict(labels=LABELS, styles=("calm", "angry"), use_style=True, d_model=32, n_heads=4,
                  enc_layers=1, dec_layers=2, ff=64)
    mac = MACVAE(MACVAEConfig(**common)).eval()
    # a trained postprocessor is not the identity: perturb it so parity covers the conv too
    with torch.no_grad():
        mac.post.conv.weight.add_(torch.randn_like(mac.post.conv.weight) * 1e-3)
    act = Actor(ActorConfig(**common)).eval()
    out = {}
    for name, m in (("macvae", mac), ("actor", act)):
        p = str(d / f"{name}.onnx")
        ox.export(m, p)
        out[name] = (m, p)
    return out


@pytest.mark.parametrize("kind", ["macvae", "actor"])
def test_parity_batch_1_and_3(exported, kind):
    model, path = exported[kind]
    for seed in range(3):
        assert ox.parity(model, path, batches=(1, 3), seed=10 * seed) < 1e-4


def test_macvae_parity_at_length_extremes(exported):
    model, path = exported["macvae"]
    ex = ox.example_inputs(model, 3, seed=5)
    ex["prev_len"] = torch.tensor([1, 100, 4])
    ex["trans_len"] = torch.tensor([0, 15, 1])
    ex["curr_len"] = torch.tensor([119, 5, 1])
    assert np.abs(ox.run_torch(model, ex) - ox.run_onnx(path, ex)).max() < 1e-4


@pytest.mark.parametrize("kind", ["macvae", "actor"])
def test_io_names_and_shapes(exported, kind):
    _, path = exported[kind]
    g = onnx.load(path).graph
    assert [i.name for i in g.input] == ox.INPUTS[kind]
    assert [o.name for o in g.output] == ["motion"]
    shape = [d.dim_value or d.dim_param for d in g.output[0].type.tensor_type.shape.dim]
    assert shape[1:] == [120, 315] and isinstance(shape[0], str)
    assert onnx.load(path).opset_import[0].version >= 17


def test_no_large_constants_besides_weights(exported):
    model, path = exported["macvae"]
    assert ox.large_constants(path, dict(model.named_parameters())) == []
    # the detector does flag a constant that is not a weight
    fake = {k: v + 1.0 for k, v in model.named_parameters()}
    assert ox.large_constants(path, fake) != []


def test_style_input_is_used(exported):
    model, path = exported["actor"]
    with torch.no_grad():
        model.style_bias.weight.normal_()
    ox.export(model, path)
    ex = ox.example_inputs(model, 2, seed=1)
    a = ox.run_onnx(path, ex)
    ex["style"] = 1 - ex["style"]
    assert not np.allclose(a, ox.run_onnx(path, ex))


def test_fixture_roundtrip(exported, tmp_path):
    model, path = exported["macvae"]
    out = tmp_path / "macvae_step.json"
    ox.write_fixture(model, path, str(out))
    fx = json.loads(out.read_text())
    assert fx["kind"] == "macvae" and set(fx["inputs"]) == set(ox.INPUTS["macvae"])
    feeds = {k: torch.tensor(v, dtype=torch.float32 if fx["input_dtypes"][k] == "float32" else torch.int64)
             for k, v in fx["inputs"].items()}
    got = ox.run_onnx(path, feeds)
    assert np.abs(got - np.array(fx["outputs"]["motion"])).max() < 1e-4
