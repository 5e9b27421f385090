"""export/official/replica.py + wrapper.py in PyTorch: the official-style forward (mask indexing)
and the gather-based wrapper agree; masks, label rows and noise act where the official code says."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from export.official import masks, synthetic
from export.official.reference import reference_motion
from export.official.replica import CVAE, OfficialConfig
from export.official.wrapper import MacvaeWrapper

CFG = synthetic.SMALL
W = 120


@pytest.fixture(scope="module")
def model():
    cvae = CVAE(OfficialConfig(**CFG))
    sd = synthetic.random_state_dict(seed=7, **CFG)
    cvae.load_state_dict({k[len("module."):]: v for k, v in sd.items()}, strict=True)
    return cvae.eval()


LABEL_IDS = list(range(10, 63))


def _prev(batch, seed):
    rng = np.random.default_rng(seed)
    rv = rng.normal(size=(batch * W * 52, 3))
    rv *= rng.uniform(0, 3.0, size=(len(rv), 1)) / np.linalg.norm(rv, axis=1, keepdims=True)  # angle < pi
    mats = Rotation.from_rotvec(rv).as_matrix()
    six = np.concatenate((mats[:, 0], mats[:, 1]), axis=1).reshape(batch, W, 312)
    trans = rng.normal(size=(batch, W, 3))
    prev = torch.from_numpy(np.concatenate((six, trans), axis=2)).float()
    return prev, torch.from_numpy(rv.reshape(batch, W, 156)).float(), torch.from_numpy(trans).float()


def _run(wrapper, prev, lengths, action, zp, zc):
    with torch.no_grad():
        return wrapper(prev, lengths[:, 0], lengths[:, 1], lengths[:, 2], action,
                       torch.zeros_like(action), zp, zc).numpy()


def test_wrapper_equals_official_style_forward(model):
    prev, aa, trans = _prev(3, 0)
    lengths = torch.tensor([[4, 0, 116], [30, 7, 50], [100, 10, 10]])
    action = torch.tensor([0, 17, 52])
    zp, zc = torch.randn(3, CFG["embed_dim"]), torch.randn(3, CFG["embed_dim"])
    got = _run(MacvaeWrapper(model, LABEL_IDS), prev, lengths, action, zp, zc)
    want = reference_motion(model, LABEL_IDS, aa, trans, lengths, action, zp, zc)
    np.testing.assert_allclose(got, want, atol=1e-4)
    for i, (_, lt, lc) in enumerate(lengths.tolist()):
        assert np.all(got[i, lt + lc:] == 0) and np.abs(got[i, : lt + lc]).max() > 0.1


def test_generation_masks_follow_the_generator():
    b = masks.generation_batch(torch.ones(1, W, 156), torch.ones(1, W, 3), torch.tensor([[10, 3, 20]]),
                               torch.tensor([42]), torch.tensor([9]))
    sub, out = b["subaction_mask"][0], b["output_mask"][0]
    assert sub[:10].eq(0).all() and sub[10:13].eq(1).all() and sub[13:33].eq(2).all() and sub[33:].eq(0).all()
    assert out[:3].eq(1).all() and out[3:23].eq(2).all() and out[23:].eq(0).all()
    assert b["S1_end_mask"][0].nonzero().flatten().tolist() == [6, 7, 8, 9]
    assert b["labels"][0].tolist() == [9, 4, 42]
    assert b["smpl_param"][0, 10:].eq(0).all() and b["smpl_param"][0, :10].eq(1).all()
    with pytest.raises(ValueError, match="masks: lengths"):
        masks.generation_batch(torch.ones(1, W, 156), torch.ones(1, W, 3), torch.tensor([[3, 3, 20]]), torch.tensor([1]))


def test_only_the_last_four_prev_frames_matter(model):
    wrapper = MacvaeWrapper(model, LABEL_IDS)
    prev, _, _ = _prev(1, 1)
    lengths, action = torch.tensor([[40, 5, 30]]), torch.tensor([3])
    zp, zc = torch.randn(1, CFG["embed_dim"]), torch.randn(1, CFG["embed_dim"])
    base = _run(wrapper, prev, lengths, action, zp, zc)
    early = prev.clone()
    early[0, :30] = prev[0, 50:80]  # frames far from the seam: neither PrevNet nor the conv sees them
    np.testing.assert_array_equal(_run(wrapper, early, lengths, action, zp, zc), base)
    late = prev.clone()
    late[0, 38, 312:] += 1.0  # inside the last 4 frames
    assert np.abs(_run(wrapper, late, lengths, action, zp, zc) - base).max() > 1e-3


def test_action_selects_its_official_embedding_row(model):
    prev, _, _ = _prev(1, 2)
    lengths, zp, zc = torch.tensor([[20, 5, 30]]), torch.zeros(1, CFG["embed_dim"]), torch.zeros(1, CFG["embed_dim"])
    base = _run(MacvaeWrapper(model, LABEL_IDS), prev, lengths, torch.tensor([5]), zp, zc)
    other = CVAE(model.cfg)
    other.load_state_dict(model.state_dict())
    with torch.no_grad():
        other.priornet.mean_actions.weight[LABEL_IDS[6]] += 1.0  # a row the action does not use
    np.testing.assert_array_equal(_run(MacvaeWrapper(other.eval(), LABEL_IDS), prev, lengths, torch.tensor([5]), zp, zc), base)
    with torch.no_grad():
        other.priornet.mean_actions.weight[LABEL_IDS[5]] += 1.0  # its row
    assert np.abs(_run(MacvaeWrapper(other.eval(), LABEL_IDS), prev, lengths, torch.tensor([5]), zp, zc) - base).max() > 1e-3


def test_encoder_posterior_shapes(model):
    b = masks.generation_batch(torch.zeros(2, W, 156), torch.zeros(2, W, 3), torch.tensor([[10, 3, 20], [8, 0, 40]]),
                               torch.tensor([12, 13]))
    sub = b["subaction_mask"]
    mean_mask = torch.stack([(sub == k).float() * b["valid_mask"] for k in range(3)], dim=2)
    mean_mask = mean_mask / mean_mask.sum(1, keepdim=True).clamp(min=1)
    with torch.no_grad():
        mu, logvar = model.encoder(torch.cat((b["smpl_param"], b["smpl_trans"]), 2), b["label_mask"],
                                   b["valid_mask"], mean_mask)
    assert mu.shape == logvar.shape == (2, 2, CFG["embed_dim"]) and torch.isfinite(mu).all()


def test_causal_hint_changes_nothing(model):
    """The replica passes tgt_is_causal=True (for export); torch's own mask detection gives the same."""
    g = torch.Generator().manual_seed(3)
    tgt, mem = torch.randn(120, 2, CFG["embed_dim"], generator=g), torch.randn(120, 2, CFG["embed_dim"], generator=g)
    pad = torch.arange(120).unsqueeze(0) >= torch.tensor([[50], [90]])
    causal = torch.triu(torch.ones(120, 120, dtype=torch.bool), diagonal=1)
    dec = model.decoder.decoder
    with torch.no_grad():
        a = dec(tgt, mem, tgt_mask=causal, tgt_key_padding_mask=pad, memory_key_padding_mask=pad)
        b = dec(tgt, mem, tgt_mask=causal, tgt_key_padding_mask=pad, memory_key_padding_mask=pad, tgt_is_causal=True)
    assert torch.equal(a, b)
