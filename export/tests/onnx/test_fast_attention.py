"""The fast decoder forms (export/onnx/fast_attention.py) equal the plain models: PyTorch and ONNX, 1e-4."""

import numpy as np
import pytest
import torch

from export.models import MACVAE, Actor, ActorConfig, MACVAEConfig
from export.models import layers as L
from export.onnx import onnx_export as ox
from export.onnx.fast_attention import FastActor, FastMACVAE, fast_model, folded_cross_attention

LABELS = ("walk", "kick", "wave")
COMMON = dict(labels=LABELS, styles=("calm", "angry"), use_style=True, d_model=32, n_heads=4,
              enc_layers=1, dec_layers=2, ff=64)


def _perturbed(model):
    """Random weights everywhere (a trained postprocessor is not the identity, biases are not 0)."""
    g = torch.Generator().manual_seed(3)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn(p.shape, generator=g) * 0.05)
    return model.eval()


def _max_diff(model, fast, seeds=range(4), batches=(1, 4)) -> float:
    """Largest |plain - fast| PyTorch output over contract example inputs of each seed and batch size."""
    return max(float(np.abs(ox.run_torch(model, ex) - ox.run_torch(fast, ex)).max())
               for seed in seeds for b in batches for ex in [ox.example_inputs(model, b, seed)])


@pytest.mark.parametrize("variant", [
    {}, {"shared_latent": True}, {"layered_pe": False}, {"prevnet_frames": "all"},
    {"n_heads": 2, "use_style": False}, {"post_kernel": 3, "conv_kernel": 3},
    {"seam_offset": True}, {"seam_offset": True, "post_residual": True},
    {"seam_offset": True, "post_residual": True, "prev_memory": 10, "label_memory": True},
    {"prev_memory": 4}, {"label_memory": True, "shared_latent": True},
])
def test_macvae_torch_equal(variant):
    torch.manual_seed(0)
    model = _perturbed(MACVAE(MACVAEConfig(**{**COMMON, **variant})))
    fast = fast_model(model)
    assert isinstance(fast, FastMACVAE)
    assert _max_diff(model, fast) < 1e-4


@pytest.mark.parametrize("variant", [{}, {"seam_offset": True, "post_residual": True, "prev_memory": 10,
                                                  "label_memory": True}])
def test_macvae_torch_equal_at_length_extremes(variant):
    torch.manual_seed(1)
    model = _perturbed(MACVAE(MACVAEConfig(**{**COMMON, **variant})))
    fast = FastMACVAE.of(model).eval()
    ex = ox.example_inputs(model, 5, seed=5)
    ex["prev_len"] = torch.tensor([1, 100, 4, 60, 2])
    ex["trans_len"] = torch.tensor([0, 15, 1, 0, 118])
    ex["curr_len"] = torch.tensor([119, 5, 1, 60, 0])
    assert np.abs(ox.run_torch(model, ex) - ox.run_torch(fast, ex)).max() < 1e-4


def test_actor_torch_equal():
    torch.manual_seed(0)
    model = _perturbed(Actor(ActorConfig(**COMMON)))
    fast = fast_model(model)
    assert isinstance(fast, FastActor)
    assert _max_diff(model, fast) < 1e-4
    ex = ox.example_inputs(model, 3, seed=9)
    ex["length"] = torch.tensor([1, 120, 7])
    assert np.abs(ox.run_torch(model, ex) - ox.run_torch(fast, ex)).max() < 1e-4


def test_folded_cross_attention_equals_repeated_memory():
    torch.manual_seed(2)
    attn = L.Attention(32, 4, 0.0).eval()
    x = torch.randn(3, 11, 32)
    mem2 = torch.randn(3, 2, 32)
    counts = torch.tensor([[3, 8], [0, 11], [11, 0]])
    w = 11
    f = torch.arange(w)[None].expand(3, w)
    memory = torch.where((f < counts[:, :1])[..., None], mem2[:, :1], mem2[:, 1:])  # z_p then z_c
    mask = L.padding_mask(f < counts.sum(1, keepdim=True), w)
    ref = attn(x, memory, mask)
    logc = torch.where(counts > 0, counts.clamp(min=1).float().log(), torch.full(counts.shape, L.NEG))
    got = folded_cross_attention(attn, x, mem2, logc)
    assert (ref - got).abs().max() < 1e-5


def test_state_dict_is_the_original():
    model = MACVAE(MACVAEConfig(**COMMON)).eval()
    fast = fast_model(model)
    a, b = model.state_dict(), fast.state_dict()
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert not fast.training


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    d = tmp_path_factory.mktemp("fast_onnx")
    torch.manual_seed(0)
    out = {}
    for name, m in (("macvae", MACVAE(MACVAEConfig(**COMMON))), ("actor", Actor(ActorConfig(**COMMON)))):
        m = _perturbed(m)
        plain, fast = str(d / f"{name}.onnx"), str(d / f"{name}_fast.onnx")
        ox.export(m, plain)
        ox.export(fast_model(m), fast)
        out[name] = (m, plain, fast)
    return out


@pytest.mark.parametrize("kind", ["macvae", "actor"])
def test_onnx_fast_equals_plain_graph(exported, kind):
    model, plain, fast = exported[kind]
    for seed in range(3):
        for b in (1, 3):
            ex = ox.example_inputs(model, b, seed=20 + seed)
            ref = ox.run_onnx(plain, ex)
            got = ox.run_onnx(fast, ex)
            assert got.shape == ref.shape == (b, 120, 315)
            assert np.abs(ref - got).max() < 1e-4
            assert np.abs(ox.run_torch(model, ex) - got).max() < 1e-4


def test_onnx_fast_macvae_length_extremes(exported):
    model, plain, fast = exported["macvae"]
    ex = ox.example_inputs(model, 3, seed=5)
    ex["prev_len"] = torch.tensor([1, 100, 4])
    ex["trans_len"] = torch.tensor([0, 15, 1])
    ex["curr_len"] = torch.tensor([119, 5, 1])
    assert np.abs(ox.run_onnx(plain, ex) - ox.run_onnx(fast, ex)).max() < 1e-4
