"""export/official/posenc.py: the official tables (frame index on the frequency axis), layering."""

from __future__ import annotations

import math

import numpy as np
import torch

from export.official import posenc, synthetic


def test_sinusoid_table_uses_the_frame_as_frequency():
    frames, channels = 120, 64
    pe = posenc.sinusoid_table(frames, channels).double().numpy()
    assert pe.shape == (frames, channels)
    for t in (0, 1, 2, 7, 118, 119):
        w = math.exp((t // 2) * 2 * (-math.log(10000.0) / frames))
        want = [math.sin(c * w) if t % 2 == 0 else math.cos(c * w) for c in range(channels)]
        np.testing.assert_allclose(pe[t], want, atol=2e-5)
    np.testing.assert_allclose(pe[0], np.sin(np.arange(channels)), atol=1e-6)  # frame 0: sin(c)
    np.testing.assert_array_equal(pe[0::2, 0], 0.0)  # channel 0 = position 0: sin 0 / cos 0
    np.testing.assert_array_equal(pe[1::2, 0], 1.0)


def test_layered_table_restarts_the_upper_half_at_the_transition_end():
    frames, channels = 120, 32
    base = posenc.sinusoid_table(frames, channels)
    pe = posenc.layered_table(frames, channels)
    assert pe.shape == (119, frames, channels)
    half = channels // 2
    for i in (0, 1, 5, 60, 118):
        assert torch.equal(pe[i, :, :half], base[:, :half])
        assert torch.equal(pe[i, :i, half:], base[:i, half:])
        assert torch.equal(pe[i, i:, half:], base[: frames - i, half:])
    np.testing.assert_allclose(pe.numpy(), synthetic.layered_pe_numpy(frames, channels), atol=1e-5)


def test_in_graph_encoding_equals_the_table_for_every_transition_length():
    frames, channels = 120, 24
    pe = posenc.layered_table(frames, channels)
    tr = torch.arange(119)
    assert torch.equal(posenc.layered_encoding(tr, frames, channels), pe[tr])
