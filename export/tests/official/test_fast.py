"""export/official/fast.py: the fast form equals the plain wrapper and the official forward on every
frame, at the edges of the input domain too, and its ONNX graph follows the generated length."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import onnx

from export.official import checkpoint, onnx_export, rotation, synthetic, variants
from export.official.fast import FastMacvaeWrapper, FoldedCross, folded_cross_attention
from export.official.reference import reference_motion
from export.official.replica import NUM_JOINTS
from export.official.wrapper import INPUT_NAMES, MacvaeWrapper

CFG = synthetic.SMALL
LABELS = list(range(5, 58))


@pytest.fixture(scope="module")
def cvae(tmp_path_factory):
    path = tmp_path_factory.mktemp("fast") / "last.pkl"
    torch.save(synthetic.random_state_dict(seed=5, **CFG), path)
    model, _ = checkpoint.load_model(path, None, CFG["nhead"])
    return model


def _feeds(lengths: list[tuple[int, int, int]], seed: int = 0) -> dict[str, np.ndarray]:
    feeds = onnx_export.random_step_inputs(len(lengths), 120, CFG["embed_dim"], len(LABELS), seed)
    for i, (lp, lt, lc) in enumerate(lengths):
        feeds["prev"][i, lp:] = 0.0
        feeds["prev_len"][i], feeds["trans_len"][i], feeds["curr_len"][i] = lp, lt, lc
    return feeds


def _run(model, feeds) -> np.ndarray:
    with torch.no_grad():
        return model(*(torch.from_numpy(feeds[n]) for n in INPUT_NAMES)).numpy()


def _reference(cvae, feeds) -> np.ndarray:
    prev = torch.from_numpy(feeds["prev"])
    b, w = prev.shape[:2]
    mats = rotation.rot6d_rows_to_matrix(prev[..., : NUM_JOINTS * 6].reshape(b, w, NUM_JOINTS, 6))
    aa = rotation.matrix_to_axis_angle(mats).reshape(b, w, -1)
    lengths = torch.from_numpy(np.stack([feeds["prev_len"], feeds["trans_len"], feeds["curr_len"]], 1))
    return reference_motion(cvae, LABELS, aa, prev[..., NUM_JOINTS * 6:], lengths, torch.from_numpy(feeds["action"]),
                            torch.from_numpy(feeds["z_p"]), torch.from_numpy(feeds["z_c"]))


# the domain's edges: shortest prev, no transition, the window filled exactly, one action frame,
# and batches whose generated lengths differ (the decoder runs on the longest)
EDGES = [
    [(4, 0, 1)], [(4, 10, 106)], [(60, 0, 60)], [(100, 19, 1)], [(17, 9, 17)],
    [(4, 0, 1), (60, 10, 50), (30, 5, 85)], [(90, 0, 30), (8, 4, 12)],
]


@pytest.mark.parametrize("lengths", EDGES)
def test_fast_equals_plain_and_official_on_every_frame(cvae, lengths):
    feeds = _feeds(lengths, seed=len(lengths))
    fast, plain = FastMacvaeWrapper(cvae, LABELS).eval(), MacvaeWrapper(cvae, LABELS).eval()
    got = _run(fast, feeds)
    np.testing.assert_allclose(got, _run(plain, feeds), atol=1e-5)
    np.testing.assert_allclose(got, _reference(cvae, feeds), atol=1e-4)
    for i, (_, lt, lc) in enumerate(lengths):
        assert np.all(got[i, lt + lc:] == 0.0)
        assert np.all(np.abs(got[i, : lt + lc]).sum(-1) > 0)


def test_folded_cross_attention_equals_repeated_memory(cvae):
    mha = cvae.decoder.decoder.layers[0].multihead_attn
    g = torch.Generator().manual_seed(0)
    x, mem = torch.randn(2, 7, CFG["embed_dim"], generator=g), torch.randn(2, 2, CFG["embed_dim"], generator=g)
    counts = [(3, 5), (0, 8)]  # the second: no transition frames, z_p absent
    for b, (lt, lc) in enumerate(counts):
        full = torch.cat((mem[b:b + 1, :1].expand(-1, lt, -1), mem[b:b + 1, 1:].expand(-1, lc, -1),
                          torch.zeros(1, 4, CFG["embed_dim"])), dim=1)  # [1, lt+lc+4, d], 4 padded keys
        pad = torch.arange(full.shape[1]).unsqueeze(0) >= lt + lc
        with torch.no_grad():
            want = mha(x[b:b + 1].transpose(0, 1), full.transpose(0, 1), full.transpose(0, 1),
                       key_padding_mask=pad, need_weights=False)[0].transpose(0, 1)
            lc_log = torch.tensor([[np.log(lt) if lt else -1e9, np.log(lc)]], dtype=torch.float32)
            got = folded_cross_attention(FoldedCross(mha), x[b:b + 1], mem[b:b + 1], lc_log)
        np.testing.assert_allclose(got.numpy(), want.numpy(), atol=1e-5)


@pytest.fixture(scope="module")
def fast_onnx(cvae, tmp_path_factory):
    return onnx_export.export(FastMacvaeWrapper(cvae, LABELS), tmp_path_factory.mktemp("fast_onnx") / "macvae.onnx")


def test_onnx_graph_matches_the_official_forward_on_the_edges(cvae, fast_onnx):
    path = fast_onnx
    for lengths in EDGES:
        feeds = _feeds(lengths, seed=7)
        np.testing.assert_allclose(onnx_export.run_onnx(path, feeds), _reference(cvae, feeds), atol=1e-4)


def test_fp16_and_int8_variants_are_made_and_judged(fast_onnx, tmp_path):
    made = variants.make(fast_onnx, tmp_path)
    fp16 = onnx.load(str(made["fp16w"]))
    assert any(i.data_type == onnx.TensorProto.FLOAT16 for i in fp16.graph.initializer)
    int8 = onnx.load(str(made["int8"]))
    assert any(n.op_type in ("DynamicQuantizeMatMul", "MatMulInteger") for n in int8.graph.node)
    for v, path in made.items():
        dev = variants.deviation(fast_onnx, path, len(LABELS))
        assert 0 < dev["max"] < 0.5, (v, dev)  # rounded, but the same motion
        assert dev["max"] == max(dev["fixture"], dev["random0"], dev["random1"], dev["random2"])
