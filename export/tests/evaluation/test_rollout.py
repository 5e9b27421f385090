import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from export.evaluation.rollout import macvae_step, multiact
from export.geometry import frame as frame_mod
from export.geometry import rotations as rot
from export.models.macvae import MACVAE, MACVAEConfig

LABELS = ("stand", "walk", "wave")


def _walk(n: int, heading: float, start=(0.0, 0.0, 0.9), seed: int = 0) -> torch.Tensor:
    """(n, 315) an upright body walking along its heading, random limb poses."""
    g = torch.Generator().manual_seed(seed)
    aa = 0.3 * torch.randn(n, 52, 3, generator=g)
    up = torch.tensor([math.pi / 2, 0.0, 0.0])  # Rx(90): rest body faces -Y
    r = rot.axis_angle_to_matrix(aa)
    r[:, 0] = rot.rot_z(torch.full((n,), heading)) @ rot.axis_angle_to_matrix(up)
    t = torch.arange(n, dtype=torch.float32)[:, None] / 20.0
    d = torch.tensor([math.sin(heading), -math.cos(heading), 0.0])
    trans = torch.tensor(start) + 1.2 * t * d
    return frame_mod.pack(r, trans)


class FakeActor(torch.nn.Module):
    """Stands in for ACTOR: a walk along a label-dependent heading."""

    def __init__(self):
        super().__init__()
        self.config = SimpleNamespace(window=120, latent=8)

    def generate(self, action, style, length, z):
        out = torch.zeros(len(action), 120, 315)
        for i, a in enumerate(action.tolist()):
            out[i, :int(length[i])] = _walk(int(length[i]), 0.5 * a, seed=i)
        return out


class HoldModel(torch.nn.Module):
    """A MACVAE stand-in that repeats the last valid (canonical) previous frame."""

    def __init__(self, canon):
        super().__init__()
        self.config = SimpleNamespace(window=120, latent=4, canon=canon)

    def generate(self, prev, prev_len, trans_len, curr_len, action, style, z_p, z_c):
        last = prev[torch.arange(prev.shape[0]), prev_len - 1]  # (B, 315)
        out = last[:, None].expand(-1, 120, -1).clone()
        n = (trans_len + curr_len)[:, None]
        return out * (torch.arange(120)[None, :] < n)[..., None]


def _tiny(canon="face_front") -> MACVAE:
    torch.manual_seed(0)
    cfg = MACVAEConfig(labels=LABELS, d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32, canon=canon)
    return MACVAE(cfg).eval()


def _root(frames: np.ndarray) -> np.ndarray:
    return frames[:, 312:315]


def test_multiact_shapes_and_spans_with_tiny_macvae():
    labels = np.array([[1, 2, 0, 1], [2, 2, 1, 0]])
    tl, al = np.array([4, 6, 5]), np.array([30, 40, 25])
    out = multiact(FakeActor(), _tiny(), labels, tl, al, torch.Generator().manual_seed(0))
    assert len(out) == 2
    for i, m in enumerate(out):
        assert len(m.steps) == 4
        assert m.steps[0].trans_start == m.steps[0].action_start == 0
        for k, s in enumerate(m.steps):
            assert s.label == labels[i, k]
            assert s.end - s.action_start == al[s.label]
            if k:
                assert s.action_start - s.trans_start == tl[s.label]
                assert s.trans_start == m.steps[k - 1].end
        assert m.frames.shape == (m.steps[-1].end, 315)
        assert np.all(np.isfinite(m.frames))


@pytest.mark.parametrize("canon", ["face_front", "zero"])
def test_seams_are_continuous_through_canonicalization(canon):
    labels = np.array([[1, 2, 0, 1, 2]] * 3)
    out = multiact(FakeActor(), HoldModel(canon), labels, np.array([4, 6, 5]), np.array([30, 40, 25]),
                   torch.Generator().manual_seed(1))
    for m in out:
        for k in range(1, len(m.steps)):
            s = m.steps[k]
            prev_end = m.frames[s.trans_start - 1]
            # uncanonicalized output starts exactly where the previous action ended
            np.testing.assert_allclose(m.frames[s.trans_start], prev_end, atol=1e-5)
            np.testing.assert_allclose(_root(m.frames[s.trans_start:s.end]), np.broadcast_to(
                prev_end[312:315], (s.end - s.trans_start, 3)), atol=1e-5)


def test_face_front_step_is_equivariant_to_heading_and_position():
    model = _tiny()
    prev = _walk(50, 0.3)
    q = rot.rot_z(torch.tensor(1.3))
    shift = torch.tensor([2.0, -1.0, 0.0])
    moved = frame_mod.with_global(prev, q @ frame_mod.global_rotation(prev),
                                  frame_mod.translation(prev) @ q.T + shift)
    args = (np.array([1]), np.array([5]), np.array([30]), 0)
    ta, aa = macvae_step(model, [prev], *args, generator=torch.Generator().manual_seed(3))
    tb, ab = macvae_step(model, [moved], *args, generator=torch.Generator().manual_seed(3))
    a, b = torch.from_numpy(np.concatenate([ta[0], aa[0]])), torch.from_numpy(np.concatenate([tb[0], ab[0]]))
    expect = frame_mod.with_global(a, q @ frame_mod.global_rotation(a), frame_mod.translation(a) @ q.T + shift)
    torch.testing.assert_close(b, expect, atol=2e-4, rtol=0)


def test_step_uses_only_the_frames_that_fit_and_rejects_bad_input():
    model = HoldModel("face_front")
    long_prev = _walk(200, 0.0).numpy()
    trans, acts = macvae_step(model, [long_prev], [1], [10], [100], 0, torch.Generator())
    assert trans[0].shape == (10, 315) and acts[0].shape == (100, 315)
    np.testing.assert_allclose(trans[0][0], long_prev[-1], atol=1e-5)
    with pytest.raises(ValueError, match="rollout.macvae_step"):
        macvae_step(model, [long_prev], [1], [10], [110], 0, torch.Generator())
    with pytest.raises(ValueError, match="previous motion 0"):
        macvae_step(model, [long_prev[:, :300]], [1], [5], [10], 0, torch.Generator())
    with pytest.raises(ValueError, match="canon"):
        macvae_step(model, [long_prev], [1], [5], [10], 0, torch.Generator(), canon="yaw")
