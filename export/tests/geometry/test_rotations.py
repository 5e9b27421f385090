import math

import numpy as np
import pytest
import torch

from export.geometry import rotations as R
from export.tests.conftest import random_rotations

EDGE_ANGLES = [0.0, 1e-12, 1e-8, 1e-4, 0.5, math.pi / 2, math.pi - 1e-3, math.pi - 1e-7, math.pi]


def _axes(g, n, dtype=torch.float64):
    v = torch.randn(n, 3, generator=g, dtype=dtype)
    return v / v.norm(dim=-1, keepdim=True)


def _is_rotation(m, tol):
    eye = torch.eye(3, dtype=m.dtype).expand(m.shape)
    assert (m @ m.transpose(-1, -2) - eye).abs().max() < tol
    assert (torch.linalg.det(m) - 1).abs().max() < tol


def test_elementary_known_values():
    v = torch.tensor([1.0, 0.0, 0.0], dtype=torch.float64)
    quarter = torch.tensor(math.pi / 2, dtype=torch.float64)
    assert torch.allclose(R.rot_z(quarter) @ v, torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64), atol=1e-15)
    assert torch.allclose(R.rot_y(quarter) @ v, torch.tensor([0.0, 0.0, -1.0], dtype=torch.float64), atol=1e-15)
    y = torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64)
    assert torch.allclose(R.rot_x(quarter) @ y, torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64), atol=1e-15)


def test_axis_angle_known_value_and_matches_elementary():
    angles = torch.linspace(-3.0, 3.0, 13, dtype=torch.float64)
    for axis, fn in enumerate((R.rot_x, R.rot_y, R.rot_z)):
        aa = torch.zeros(13, 3, dtype=torch.float64)
        aa[:, axis] = angles
        assert torch.allclose(R.axis_angle_to_matrix(aa), fn(angles), atol=1e-14)


@pytest.mark.parametrize("angle", EDGE_ANGLES)
def test_axis_angle_round_trip_edge_angles(gen, angle):
    aa = _axes(gen, 200) * angle
    m = R.axis_angle_to_matrix(aa)
    _is_rotation(m, 1e-13)
    back = R.matrix_to_axis_angle(m)
    assert (back.norm(dim=-1) - angle).abs().max() < 1e-9
    assert (R.axis_angle_to_matrix(back) - m).abs().max() < 1e-12
    if angle < math.pi - 1e-6:  # below pi the vector itself is unique
        assert (back - aa).abs().max() < 1e-9


def test_axis_angle_angle_range(gen):
    back = R.matrix_to_axis_angle(random_rotations(gen, (500,)))
    ang = back.norm(dim=-1)
    assert float(ang.max()) <= math.pi + 1e-12 and float(ang.min()) >= 0.0


def test_quaternion_round_trip_sign_and_known_value(gen):
    m = random_rotations(gen, (500,))
    q = R.matrix_to_quaternion(m)
    assert (q[..., 0] >= 0).all()
    assert (q.norm(dim=-1) - 1).abs().max() < 1e-14
    assert (R.quaternion_to_matrix(q) - m).abs().max() < 1e-13
    # 90 degrees about z: (cos 45, 0, 0, sin 45)
    qz = R.matrix_to_quaternion(R.rot_z(torch.tensor(math.pi / 2, dtype=torch.float64)))
    s = math.sqrt(0.5)
    assert torch.allclose(qz, torch.tensor([s, 0, 0, s], dtype=torch.float64), atol=1e-15)


@pytest.mark.parametrize("angle", EDGE_ANGLES)
def test_quaternion_near_zero_and_pi(gen, angle):
    aa = _axes(gen, 100) * angle
    m = R.axis_angle_to_matrix(aa)
    q = R.matrix_to_quaternion(m)
    assert (R.quaternion_to_matrix(q) - m).abs().max() < 1e-12
    q2 = R.axis_angle_to_quaternion(aa)
    # same rotation: equal up to sign (sign is ambiguous only at exactly pi)
    assert torch.minimum((q - q2).abs().amax(-1), (q + q2).abs().amax(-1)).max() < 1e-9
    if angle < math.pi:  # at exactly pi, v and -v are the same rotation
        assert (R.quaternion_to_axis_angle(q2) - R.matrix_to_axis_angle(m)).norm(dim=-1).max() < 1e-8


def test_quaternion_multiply_matches_matrix_product(gen):
    a = R.matrix_to_quaternion(random_rotations(gen, (50,)))
    b = R.matrix_to_quaternion(random_rotations(gen, (50,)))
    lhs = R.quaternion_to_matrix(R.quaternion_multiply(a, b))
    assert (lhs - R.quaternion_to_matrix(a) @ R.quaternion_to_matrix(b)).abs().max() < 1e-13


def test_rot6d_rows_and_round_trip(gen):
    m = random_rotations(gen, (7, 9))
    d6 = R.matrix_to_rot6d(m)
    assert d6.shape == (7, 9, 6)
    assert torch.equal(d6[..., :3], m[..., 0, :]) and torch.equal(d6[..., 3:], m[..., 1, :])
    assert (R.rot6d_to_matrix(d6) - m).abs().max() < 1e-14


def test_rot6d_gram_schmidt_of_raw_input(gen):
    raw = torch.randn(300, 6, generator=gen, dtype=torch.float64)
    m = R.rot6d_to_matrix(raw)
    _is_rotation(m, 1e-13)
    a1 = raw[:, :3] / raw[:, :3].norm(dim=-1, keepdim=True)
    assert (m[:, 0] - a1).abs().max() < 1e-14  # first row keeps the direction of a1
    # second row lies in the plane of a1, a2 on a2's side
    assert ((m[:, 1] * raw[:, 3:]).sum(-1) > 0).all()
    assert (torch.linalg.det(torch.stack((m[:, 0], m[:, 1], raw[:, 3:]), 1))).abs().max() < 1e-12


def test_euler_zyx_convention_and_round_trip(gen):
    e = torch.stack((torch.rand(400, generator=gen) * 6 - 3, torch.rand(400, generator=gen) * 3 - 1.5,
                     torch.rand(400, generator=gen) * 6 - 3), -1).double()
    m = R.euler_zyx_to_matrix(e)
    assert (m - R.rot_z(e[:, 0]) @ R.rot_y(e[:, 1]) @ R.rot_x(e[:, 2])).abs().max() < 1e-15
    assert (R.matrix_to_euler_zyx(m) - e).abs().max() < 1e-12
    mats = random_rotations(gen, (400,))
    back = R.matrix_to_euler_zyx(mats)
    assert (back[:, 1].abs() <= math.pi / 2 + 1e-12).all()
    assert (R.euler_zyx_to_matrix(back) - mats).abs().max() < 1e-13


@pytest.mark.parametrize("b", [math.pi / 2, -math.pi / 2])
def test_euler_zyx_gimbal_lock(b):
    e = torch.tensor([[0.7, b, -0.4], [-2.0, b, 1.1]], dtype=torch.float64)
    m = R.euler_zyx_to_matrix(e)
    back = R.matrix_to_euler_zyx(m)
    assert (back[:, 1] - b).abs().max() < 1e-7
    assert (R.euler_zyx_to_matrix(back) - m).abs().max() < 1e-7


def test_slerp_endpoints_midpoint_and_shortest_path(gen):
    q0 = R.matrix_to_quaternion(random_rotations(gen, (20,)))
    q1 = R.matrix_to_quaternion(random_rotations(gen, (20,)))
    assert (R.quaternion_slerp(q0, q1, 0.0) - q0).abs().max() < 1e-12
    end = R.quaternion_slerp(q0, q1, 1.0)
    assert (R.quaternion_to_matrix(end) - R.quaternion_to_matrix(q1)).abs().max() < 1e-12
    # half way about z from 0 to 90 degrees is 45 degrees; -q1 takes the same (short) path
    a = R.matrix_to_quaternion(R.rot_z(torch.tensor(0.0, dtype=torch.float64)))
    b = R.matrix_to_quaternion(R.rot_z(torch.tensor(math.pi / 2, dtype=torch.float64)))
    mid = R.quaternion_to_matrix(R.quaternion_slerp(a, -b, 0.5))
    assert (mid - R.rot_z(torch.tensor(math.pi / 4, dtype=torch.float64))).abs().max() < 1e-14
    # constant angular speed
    ts = torch.linspace(0, 1, 11, dtype=torch.float64)
    qs = R.quaternion_slerp(q0[:1].expand(11, 4), q1[:1].expand(11, 4), ts)
    steps = (qs[1:] * qs[:-1]).sum(-1).abs()
    assert (steps - steps[0]).abs().max() < 1e-12
    # identical inputs do not produce NaN
    assert torch.isfinite(R.quaternion_slerp(q0, q0, 0.3)).all()


def test_float32_batched_and_numpy():
    g = torch.Generator().manual_seed(3)
    aa = torch.randn(4, 5, 3, generator=g)
    m = R.axis_angle_to_matrix(aa)
    assert m.dtype == torch.float32 and m.shape == (4, 5, 3, 3)
    assert (R.axis_angle_to_matrix(R.matrix_to_axis_angle(m)) - m).abs().max() < 1e-5
    assert (R.quaternion_to_matrix(R.matrix_to_quaternion(m)) - m).abs().max() < 1e-5
    out = R.matrix_to_euler_zyx(m.double().numpy())
    assert isinstance(out, np.ndarray) and out.shape == (4, 5, 3)
    assert np.allclose(R.euler_zyx_to_matrix(out), m.double().numpy(), atol=1e-6)


def test_gradients_finite_at_zero_and_correct():
    aa = torch.zeros(3, 3, dtype=torch.float64, requires_grad=True)
    R.axis_angle_to_matrix(aa).sum().backward()
    assert torch.isfinite(aa.grad).all()
    x = torch.tensor([[0.3, -0.2, 0.9]], dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(R.axis_angle_to_matrix, (x,))
    d = torch.randn(2, 6, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(R.rot6d_to_matrix, (d,))
    m = R.axis_angle_to_matrix(torch.tensor([[0.4, 0.5, -0.6]], dtype=torch.float64)).requires_grad_(True)
    assert torch.autograd.gradcheck(R.matrix_to_axis_angle, (m,))


def test_bad_shapes_raise_with_module_name():
    with pytest.raises(ValueError, match="rotations.axis_angle_to_matrix"):
        R.axis_angle_to_matrix(torch.zeros(4, 2))
    with pytest.raises(ValueError, match=r"rotations.rot6d_to_matrix.*\(4, 5\)"):
        R.rot6d_to_matrix(torch.zeros(4, 5))
    with pytest.raises(TypeError, match="rotations.matrix_to_quaternion"):
        R.matrix_to_quaternion(torch.zeros(3, 3, dtype=torch.int64))
