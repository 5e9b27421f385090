"""Canonical training examples: MACVAE windows about the last S_p frame, ACTOR segments face-front."""

import torch

from export.geometry import canonicalize as cm
from export.geometry import frame as frame_mod
from export.geometry.rotations import yaw_zyx
from export.training.examples import canonical_windows, synthetic


def test_canonical_windows_anchor_last_prev_frame():
    d = synthetic("macvae", 6, 3, seed=3)
    # rotate + shift the world copy, canonicalize again: same canonical windows
    yaw = torch.tensor(0.7)
    rz = torch.tensor([[torch.cos(yaw), -torch.sin(yaw), 0], [torch.sin(yaw), torch.cos(yaw), 0], [0, 0, 1.0]])
    world = cm.apply(d.frames, rz.expand(6, 3, 3), torch.tensor([0.5, -2.0, 0.0]).expand(6, 3))
    total = d.prev_len + d.trans_len + d.curr_len
    again = canonical_windows(world, d.prev_len, total, "face_front")
    valid = (torch.arange(120)[None, :] < total[:, None])
    assert torch.allclose(again[valid], d.frames[valid], atol=1e-4)
    anchor = again[torch.arange(6), d.prev_len - 1]
    assert torch.allclose(anchor[:, 312:], torch.zeros(6, 3), atol=1e-5)
    assert torch.all(again[~valid] == 0)


def test_canonical_segments_keep_height_and_face_front():
    d = synthetic("actor", 4, 3, seed=4)
    first = d.frames[:, 0]
    assert torch.allclose(first[:, 312:314], torch.zeros(4, 2), atol=1e-5)
    assert torch.allclose(first[:, 314], torch.full((4,), 0.9), atol=1e-5)
    assert torch.allclose(yaw_zyx(frame_mod.global_rotation(first)), torch.zeros(4), atol=1e-5)
