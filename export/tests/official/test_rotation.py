"""export/official/rotation.py against scipy (float64), incl. angles at 0 and near pi, and in ONNX."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from export.official import rotation


def _random_rotvecs(n: int, seed: int, max_angle: float = np.pi) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return axis * rng.uniform(0, max_angle, size=(n, 1))


def _near_pi(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    gaps = np.concatenate(([0.0], 10.0 ** -rng.uniform(1, 7, size=n - 1)))
    return axis * (np.pi - gaps)[:, None]


def test_axis_angle_to_matrix_matches_scipy():
    rv = np.concatenate((_random_rotvecs(500, 0), np.zeros((1, 3)), 1e-9 * np.ones((1, 3))))
    got = rotation.axis_angle_to_matrix(torch.from_numpy(rv)).numpy()
    np.testing.assert_allclose(got, Rotation.from_rotvec(rv).as_matrix(), atol=1e-12)
    assert np.array_equal(rotation.axis_angle_to_matrix(torch.zeros(3)).numpy(), np.eye(3))


@pytest.mark.parametrize("maker", [_random_rotvecs, _near_pi])
def test_matrix_to_axis_angle_is_the_inverse(maker):
    rv = maker(800, 1)
    mats = Rotation.from_rotvec(rv).as_matrix()
    got = rotation.matrix_to_axis_angle(torch.from_numpy(mats)).numpy()
    angle = np.linalg.norm(got, axis=1)
    assert angle.max() <= np.pi + 1e-12
    np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), mats, atol=1e-10)
    safe = np.linalg.norm(rv, axis=1) < np.pi - 1e-6  # away from the +/- axis ambiguity at pi
    np.testing.assert_allclose(got[safe], rv[safe], atol=1e-8)


def test_matrix_to_axis_angle_float32_near_pi_and_zero():
    rv = np.concatenate((_near_pi(400, 2), _random_rotvecs(100, 3, 1e-4), np.zeros((1, 3))))
    mats = Rotation.from_rotvec(rv).as_matrix().astype(np.float32)
    got = rotation.matrix_to_axis_angle(torch.from_numpy(mats)).numpy().astype(np.float64)
    assert np.isfinite(got).all()
    np.testing.assert_allclose(Rotation.from_rotvec(got).as_matrix(), mats, atol=2e-6)


def test_rows_6d_round_trip_and_gram_schmidt():
    mats = Rotation.from_rotvec(_random_rotvecs(300, 4)).as_matrix()
    six = rotation.matrix_to_rot6d_rows(torch.from_numpy(mats))
    np.testing.assert_array_equal(six.numpy(), np.concatenate((mats[:, 0], mats[:, 1]), axis=1))
    raw = six * 3.0 + 0.01 * torch.randn(six.shape, dtype=six.dtype, generator=torch.Generator().manual_seed(0))
    back = rotation.rot6d_rows_to_matrix(raw).numpy()
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", back, back), np.broadcast_to(np.eye(3), back.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(back), 1.0, atol=1e-12)
    np.testing.assert_allclose(back, mats, atol=0.05)


def test_official_6d_reads_two_columns():
    mats = Rotation.from_rotvec(_random_rotvecs(300, 5)).as_matrix()
    official = mats[:, :, :2].reshape(-1, 6)  # [R00, R01, R10, R11, R20, R21]
    got = rotation.official_rot6d_to_matrix(torch.from_numpy(official)).numpy()
    np.testing.assert_allclose(got, mats, atol=1e-12)
    rows = torch.from_numpy(np.concatenate((mats[:, 0], mats[:, 1]), axis=1))
    assert not np.allclose(rotation.official_rot6d_to_matrix(rows).numpy(), mats, atol=1e-3)


class _SixToAxisAngle(torch.nn.Module):
    def forward(self, six):  # [N, 6] -> [N, 3]
        return rotation.matrix_to_axis_angle(rotation.rot6d_rows_to_matrix(six))


def test_onnx_six_to_axis_angle_is_robust_near_pi(tmp_path):
    import onnxruntime as ort

    rv = np.concatenate((_near_pi(300, 6), _random_rotvecs(300, 7)))
    mats = Rotation.from_rotvec(rv).as_matrix()
    six = np.concatenate((mats[:, 0], mats[:, 1]), axis=1).astype(np.float32)
    path = tmp_path / "six_to_aa.onnx"
    prog = torch.onnx.export(_SixToAxisAngle().eval(), (torch.from_numpy(six),), dynamo=True, opset_version=18,
                             input_names=["six"], output_names=["aa"])
    prog.save(str(path))
    got = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).run(None, {"six": six})[0]
    assert np.isfinite(got).all() and np.linalg.norm(got, axis=1).max() <= np.pi + 1e-5
    np.testing.assert_allclose(Rotation.from_rotvec(got.astype(np.float64)).as_matrix(), mats, atol=3e-6)
