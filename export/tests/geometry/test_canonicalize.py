import math

import pytest
import torch

from export.geometry import canonicalize as canon, frame, rotations as R
from export.tests.conftest import random_frames


def _upright_walk(g, t=12, dtype=torch.float64):
    """Frames whose global orientation has a clear yaw and a small lean (no gimbal issues)."""
    f = random_frames(g, (t,), dtype)
    e = torch.stack((torch.linspace(-2.5, 2.8, t), 0.3 * torch.sin(torch.arange(t) * 0.7),
                     math.pi / 2 + 0.2 * torch.cos(torch.arange(t) * 0.5)), -1).to(dtype)
    r0 = R.euler_zyx_to_matrix(e)
    return frame.with_global(f, r0, frame.translation(f))


def test_face_front_anchor_zero_yaw_keeps_pitch_roll(gen):
    f = _upright_walk(gen)
    for anchor in (0, 5, 11, -1):
        out = canon.face_front(f, anchor)
        e_before = R.matrix_to_euler_zyx(frame.global_rotation(f[anchor]))
        e_after = R.matrix_to_euler_zyx(frame.global_rotation(out.frames[anchor]))
        assert abs(float(e_after[0])) < 1e-12
        assert (e_after[1:] - e_before[1:]).abs().max() < 1e-12
        assert out.frames[anchor, 312:].abs().max() < 1e-15  # anchor translation -> 0
        assert torch.equal(out.frames[:, 6:312], f[:, 6:312])  # joints untouched
        # C is a pure rotation about world z
        assert torch.allclose(out.C[2], torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))


def test_face_front_preserves_height_and_is_yaw_invariant(gen):
    f = _upright_walk(gen)
    out = canon.face_front(f, 4)
    # world z (height) of every frame relative to the anchor is unchanged: ground stays ground
    dz = f[:, 314] - f[4, 314]
    assert (out.frames[:, 314] - dz).abs().max() < 1e-13
    # rotating the whole motion about world z and shifting it gives the same canonical motion
    rz = R.rot_z(torch.tensor(1.234, dtype=torch.float64))
    moved = frame.with_global(f, rz @ frame.global_rotation(f),
                              (rz @ frame.translation(f)[..., None])[..., 0] + torch.tensor([3.0, -1.0, 0.5]).double())
    out2 = canon.face_front(moved, 4)
    assert (out2.frames - out.frames).abs().max() < 1e-12


def test_zero_canon_anchor_is_identity(gen):
    f = random_frames(gen, (2, 9))
    anchors = torch.tensor([3, 8])
    out = canon.zero(f, anchors)
    for b, a in enumerate(anchors.tolist()):
        r = frame.global_rotation(out.frames[b, a])
        assert (r - torch.eye(3, dtype=torch.float64)).abs().max() < 1e-13
        assert out.frames[b, a, 312:].abs().max() < 1e-15


def test_inverse_round_trips_batched(gen):
    f = _upright_walk(gen).expand(3, 12, 315).clone()
    anchors = torch.tensor([0, 6, 11])
    for method in (canon.face_front, canon.zero):
        out = method(f, anchors)
        assert out.frames.shape == (3, 12, 315) and out.C.shape == (3, 3, 3) and out.origin.shape == (3, 3)
        back = canon.uncanonicalize(out.frames, out.C, out.origin)
        assert (back - f).abs().max() < 1e-13
        # each batch item used its own anchor
        for b, a in enumerate(anchors.tolist()):
            single = method(f[b], a)
            assert (single.frames - out.frames[b]).abs().max() < 1e-14


def test_zero_vs_face_front_differ_by_pitch_roll(gen):
    f = _upright_walk(gen)
    ff, zr = canon.face_front(f, 7), canon.zero(f, 7)
    # face-front anchor = Ry(b) Rx(c); zero anchor = I; they differ unless the anchor is upright
    e = R.matrix_to_euler_zyx(frame.global_rotation(f[7]))
    expect = R.rot_y(e[1]) @ R.rot_x(e[2])
    assert (frame.global_rotation(ff.frames[7]) - expect).abs().max() < 1e-12
    assert (frame.global_rotation(zr.frames[7]) - expect).abs().max() > 0.1


def test_float32_and_bad_anchor(gen):
    f = _upright_walk(gen, dtype=torch.float32)
    out = canon.face_front(f, 2)
    assert out.frames.dtype == torch.float32
    with pytest.raises(ValueError, match="canonicalize.anchor_frame: anchor .* out of range for T = 12"):
        canon.face_front(f, 12)
    with pytest.raises(TypeError, match="canonicalize.anchor_frame: anchor must be integer"):
        canon.zero(f, 2.0)
    with pytest.raises(ValueError, match=r"canonicalize.face_front: frames must be \(\.\.\., T, 315\)"):
        canon.face_front(f[:, :300], 0)
