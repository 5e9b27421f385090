"""Graph variants (export/onnx/optimize.py) keep the contract I/O; the fused ones keep parity (1e-4)."""

import os

import numpy as np
import onnx
import pytest
import torch

from export.models import MACVAE, MACVAEConfig
from export.onnx import onnx_export as ox
from export.onnx import optimize
from export.onnx.fast_attention import fast_model
from export.onnx.flops import count

COMMON = dict(labels=("walk", "kick", "wave"), styles=("calm", "angry"), use_style=True, d_model=32,
              n_heads=4, enc_layers=1, dec_layers=2, ff=64)


@pytest.fixture(scope="module")
def variants(tmp_path_factory):
    d = tmp_path_factory.mktemp("variants")
    torch.manual_seed(0)
    model = MACVAE(MACVAEConfig(**COMMON)).eval()
    with torch.no_grad():
        for p in model.parameters():
            p.add_(torch.randn_like(p) * 0.05)
    plain, fast = str(d / "macvae.onnx"), str(d / "macvae.fast.onnx")
    ox.export(model, plain)
    ox.export(fast_model(model), fast)
    return model, plain, fast, optimize.make_variants(fast, str(d), optimize.VARIANTS)


def _io(path):
    g = onnx.load(path).graph
    return [i.name for i in g.input], [o.name for o in g.output]


def test_every_variant_keeps_the_contract_io(variants):
    _, plain, _, made = variants
    assert set(made) == set(optimize.VARIANTS)
    for v, p in made.items():
        assert _io(p) == _io(plain), v
        feeds = optimize.random_feeds(p, 2)
        assert optimize.run(p, feeds).shape == (2, 120, 315)


@pytest.mark.parametrize("variant", ["ort", "onnxscript"])
def test_fused_variants_equal_the_plain_graph(variants, variant):
    _, plain, _, made = variants
    assert optimize.parity(plain, made[variant], batches=(1, 3), seeds=(0, 1, 2)) < 1e-4


def test_fp16_weights_halve_the_file_and_stay_close(variants):
    _, _, fast, made = variants
    assert os.path.getsize(made["fp16w"]) < 0.6 * os.path.getsize(fast)
    assert optimize.parity(fast, made["fp16w"]) < 5e-2


def test_int8_is_smaller_and_finite(variants):
    _, _, fast, made = variants
    assert os.path.getsize(made["int8"]) < os.path.getsize(fast)
    out = optimize.run(made["int8"], optimize.random_feeds(made["int8"], 1))
    assert np.isfinite(out).all()


def test_flops_fast_graph_counts_fewer(variants):
    model, plain, fast, _ = variants
    feeds = optimize.random_feeds(plain, 1, seed=4)
    a, b = count(plain, feeds), count(fast, feeds)
    assert 0 < b["total"] < a["total"]
    assert b["attention"] < a["attention"]


def test_flops_of_a_hand_built_graph(tmp_path):
    from onnx import TensorProto, helper, numpy_helper
    w = numpy_helper.from_array(np.ones((3, 4), np.float32), "w")
    k = numpy_helper.from_array(np.ones((5, 4, 3), np.float32), "k")  # Conv: Cout 5, Cin 4, kernel 3
    nodes = [helper.make_node("MatMul", ["x", "w"], ["h"]),                 # (2,6,3)@(3,4): 2*2*6*4*3
             helper.make_node("MatMul", ["h", "ht"], ["a"]),                # (2,6,4)@(2,4,6): 2*2*6*6*4
             helper.make_node("Transpose", ["h"], ["ht"], perm=[0, 2, 1]),
             helper.make_node("Conv", ["ht", "k"], ["c"])]                  # out (2,5,4): 2*40*12
    g = helper.make_graph([nodes[0], nodes[2], nodes[1], nodes[3]], "g",
                          [helper.make_tensor_value_info("x", TensorProto.FLOAT, [2, 6, 3])],
                          [helper.make_tensor_value_info("a", TensorProto.FLOAT, None),
                           helper.make_tensor_value_info("c", TensorProto.FLOAT, None)], [w, k])
    p = str(tmp_path / "g.onnx")
    onnx.save(helper.make_model(g, opset_imports=[helper.make_opsetid("", 18)]), p)
    c = count(p, {"x": np.zeros((2, 6, 3), np.float32)})
    assert c["matmul_weights"] == 2 * 2 * 6 * 4 * 3
    assert c["attention"] == 2 * 2 * 6 * 6 * 4
    assert c["conv"] == 2 * (2 * 5 * 4) * (4 * 3)
    assert c["total"] == c["matmul_weights"] + c["attention"] + c["conv"]
