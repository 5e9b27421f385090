import math

import pytest
import torch

from export.geometry import frame, kinematics as K, rotations as R
from export.geometry.skeleton import PARENTS
from export.tests.conftest import random_frames, random_rotations


def _rest(g):
    return torch.randn(52, 3, generator=g, dtype=torch.float64) * 0.3


def _reference_fk(rest, rots, trans):
    """Plain per-frame 4x4 homogeneous chain (independent of the implementation under test)."""
    out_p, out_g = [], []
    for b in range(rots.shape[0]):
        mats = []
        for j in range(52):
            t = torch.eye(4, dtype=rest.dtype)
            t[:3, :3] = rots[b, j]
            t[:3, 3] = rest[j] + trans[b] if j == 0 else rest[j] - rest[PARENTS[j]]
            mats.append(t if j == 0 else mats[PARENTS[j]] @ t)
        m = torch.stack(mats)
        out_g.append(m[:, :3, :3])
        out_p.append(m[:, :3, 3])
    return torch.stack(out_g), torch.stack(out_p)


def test_rest_pose_returns_rest_joints(gen):
    rest = _rest(gen)
    eye = torch.eye(3, dtype=torch.float64).expand(52, 3, 3)
    g, p = K.forward_kinematics(rest, PARENTS, eye, torch.zeros(3, dtype=torch.float64))
    assert torch.allclose(p, rest, atol=1e-15) and torch.allclose(g, eye)
    x = torch.tensor([0.5, -1.0, 2.0], dtype=torch.float64)
    _, p = K.forward_kinematics(rest, PARENTS, eye, x)
    assert torch.allclose(p, rest + x, atol=1e-15)


def test_matches_reference_chain(gen):
    rest = _rest(gen)
    rots = random_rotations(gen, (3, 52))
    trans = torch.randn(3, 3, generator=gen, dtype=torch.float64)
    g, p = K.forward_kinematics(rest, PARENTS, rots, trans)
    g_ref, p_ref = _reference_fk(rest, rots, trans)
    assert (g - g_ref).abs().max() < 1e-13 and (p - p_ref).abs().max() < 1e-13


def test_known_value_root_rotation():
    # pelvis at 0, left_hip at +x 0.1: rotating the root 90 deg about z puts the hip at +y 0.1
    rest = torch.zeros(52, 3, dtype=torch.float64)
    rest[1] = torch.tensor([0.1, 0.0, 0.0])
    rots = torch.eye(3, dtype=torch.float64).repeat(52, 1, 1)
    rots[0] = R.rot_z(torch.tensor(math.pi / 2, dtype=torch.float64))
    _, p = K.forward_kinematics(rest, PARENTS, rots, torch.zeros(3, dtype=torch.float64))
    assert torch.allclose(p[1], torch.tensor([0.0, 0.1, 0.0], dtype=torch.float64), atol=1e-15)


def test_frames_entry_point_and_batching(gen):
    rest = _rest(gen)
    f = random_frames(gen, (2, 4))
    g, p = K.forward_kinematics_frames(f, rest, PARENTS)
    assert g.shape == (2, 4, 52, 3, 3) and p.shape == (2, 4, 52, 3)
    mats, trans = frame.unpack(f[1, 2])
    _, p_one = K.forward_kinematics(rest, PARENTS, mats, trans)
    assert (p[1, 2] - p_one).abs().max() < 1e-14


def test_skinning_moves_joints_and_rigid_vertices(gen):
    rest = _rest(gen)
    f = random_frames(gen, (5,))
    g, p = K.forward_kinematics_frames(f, rest, PARENTS)
    a = K.skinning_transforms(g, p, rest)
    assert a.shape == (5, 52, 3, 4)
    # A_j maps the rest joint j to its posed position
    posed_joints = (a[..., :3] @ rest[..., None])[..., 0] + a[..., 3]
    assert (posed_joints - p).abs().max() < 1e-13
    # a vertex fully bound to joint j keeps its offset in j's frame
    verts = torch.randn(52, 3, generator=gen, dtype=torch.float64)
    idx = torch.stack([torch.arange(52)] + [torch.zeros(52, dtype=torch.long)] * 3, -1)
    w = torch.tensor([1.0, 0.0, 0.0, 0.0], dtype=torch.float64).expand(52, 4)
    v = K.lbs(a, verts, idx, w)
    expect = p + (g @ (verts - rest)[..., None])[..., 0]
    assert (v - expect).abs().max() < 1e-13


def test_lbs_blends_and_subset(gen):
    rest = _rest(gen)
    f = random_frames(gen, (3,))
    g, p = K.forward_kinematics_frames(f, rest, PARENTS)
    a = K.skinning_transforms(g, p, rest)
    n = 40
    verts = torch.randn(n, 3, generator=gen, dtype=torch.float64)
    idx = torch.randint(0, 52, (n, 4), generator=gen)
    w = torch.rand(n, 4, generator=gen, dtype=torch.float64)
    w = w / w.sum(-1, keepdim=True)
    v = K.lbs(a, verts, idx, w)
    # explicit per-vertex sum of weighted transforms
    vh = torch.cat((verts, torch.ones(n, 1, dtype=torch.float64)), -1)
    ref = torch.zeros(3, n, 3, dtype=torch.float64)
    for k in range(4):
        ref += w[:, k, None] * (a[:, idx[:, k]] @ vh[..., None])[..., 0]
    assert (v - ref).abs().max() < 1e-13
    ids = torch.tensor([5, 0, 39, 5])
    assert (K.lbs(a, verts, idx, w, ids) - v[:, ids]).abs().max() < 1e-15
    # identity pose leaves the mesh at rest
    eye = frame.identity_frames((), torch.float64)
    _, v_rest = K.skin_frames(eye, rest, PARENTS, verts, idx, w)
    assert (v_rest - verts).abs().max() < 1e-14


def test_gradients_flow_float32(gen):
    rest = _rest(gen).float()
    f = random_frames(gen, (2,)).float().requires_grad_(True)
    verts = torch.randn(10, 3, generator=gen)
    idx = torch.randint(0, 52, (10, 4), generator=gen).to(torch.int32)
    w = torch.full((10, 4), 0.25)
    p, v = K.skin_frames(f, rest, PARENTS, verts, idx, w)
    assert p.dtype == torch.float32 and v.shape == (2, 10, 3)
    (p.square().sum() + v.square().sum()).backward()
    assert torch.isfinite(f.grad).all() and f.grad.abs().sum() > 0


def test_bad_inputs_raise():
    eye = torch.eye(3).expand(52, 3, 3)
    with pytest.raises(ValueError, match="kinematics.forward_kinematics: parent of joint 3"):
        K.forward_kinematics(torch.zeros(52, 3), [-1, 0, 0, 5] + [0] * 48, eye, torch.zeros(3))
    with pytest.raises(ValueError, match=r"rest_joints must be \(\.\.\., 52, 3\)"):
        K.forward_kinematics(torch.zeros(24, 3), PARENTS, eye, torch.zeros(3))
    with pytest.raises(ValueError, match="kinematics.blend_weights: skin index out of range"):
        K.lbs(torch.zeros(52, 3, 4), torch.zeros(2, 3), torch.tensor([[0, 0, 0, 52]] * 2), torch.ones(2, 4))
