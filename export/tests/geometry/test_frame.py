import pytest
import torch

from export.geometry import frame, rotations as R
from export.tests.conftest import random_frames, random_rotations


def test_pack_layout(gen):
    mats = random_rotations(gen, (3, 52))
    trans = torch.randn(3, 3, generator=gen, dtype=torch.float64)
    f = frame.pack(mats, trans)
    assert f.shape == (3, 315)
    assert torch.equal(f[:, 0:6], R.matrix_to_rot6d(mats[:, 0]))
    j = 17  # joint j lives at 6 + 6 (j - 1)
    assert torch.equal(f[:, 6 + 6 * (j - 1): 12 + 6 * (j - 1)], R.matrix_to_rot6d(mats[:, j]))
    assert torch.equal(f[:, 312:], trans)


def test_pack_unpack_round_trip(gen):
    f = random_frames(gen, (2, 5))
    mats, trans = frame.unpack(f)
    assert mats.shape == (2, 5, 52, 3, 3) and trans.shape == (2, 5, 3)
    assert (frame.pack(mats, trans) - f).abs().max() < 1e-14


def test_axis_angle_round_trip(gen):
    poses = torch.randn(4, 156, generator=gen, dtype=torch.float64)
    poses = poses / poses.reshape(4, 52, 3).norm(dim=-1).repeat_interleave(3, -1) * 2.5  # angles 2.5 < pi
    trans = torch.randn(4, 3, generator=gen, dtype=torch.float64)
    f = frame.from_axis_angle(poses, trans)
    back, t2 = frame.to_axis_angle(f)
    assert (back - poses).abs().max() < 1e-12 and torch.equal(t2, trans)


def test_identity_frames():
    f = frame.identity_frames((2,), torch.float64)
    mats, trans = frame.unpack(f)
    assert torch.allclose(mats, torch.eye(3, dtype=torch.float64).expand(2, 52, 3, 3))
    assert torch.equal(trans, torch.zeros(2, 3, dtype=torch.float64))


def test_bad_inputs():
    with pytest.raises(ValueError, match=r"frame.unpack.*\(4, 314\)"):
        frame.unpack(torch.zeros(4, 314))
    with pytest.raises(ValueError, match="frame.pack"):
        frame.pack(torch.zeros(51, 3, 3), torch.zeros(3))
    with pytest.raises(ValueError, match="frame.from_axis_angle"):
        frame.from_axis_angle(torch.zeros(2, 159), torch.zeros(2, 3))
