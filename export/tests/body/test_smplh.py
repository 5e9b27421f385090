"""export/body/smplh.py reads a user's SMPL-H npz by the page's rules (src/core/smplh.ts), and the
training bodies (export/training/bodies.py): SMPL-H vertices, or joint positions when there is none."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from export.body.smplh import SmplhError, read_smplh
from export.geometry import kinematics
from export.geometry import rotations as rot
from export.geometry.skeleton import PARENTS
from export.training import bodies, losses


def random_smplh(path, n: int = 60, seed: int = 0, **override) -> dict:
    """A random model in the AMASS/MANO smplh npz layout (small N; not a body)."""
    rng = np.random.default_rng(seed)
    w = rng.random((n, 52)) ** 4
    w /= w.sum(1, keepdims=True)
    jreg = rng.random((52, n))
    jreg /= jreg.sum(1, keepdims=True)
    kt = np.stack([np.array(PARENTS, dtype=np.int64), np.arange(52)]).astype(np.uint32)  # root parent 2^32 - 1
    arrays = {"v_template": rng.normal(size=(n, 3)) * 0.3, "f": rng.integers(0, n, (2 * n, 3)).astype(np.uint32),
              "weights": w, "J_regressor": jreg, "kintree_table": kt, "shapedirs": rng.normal(size=(n, 3, 16)) * 0.01,
              "posedirs": np.zeros((n, 3, 459))}
    arrays.update(override)
    np.savez(path, **{k: v for k, v in arrays.items() if v is not None})
    return arrays


def test_reads_the_page_layout_with_betas(tmp_path):
    a = random_smplh(tmp_path / "m.npz")
    betas = np.linspace(-1, 1, 10)
    b = read_smplh(tmp_path / "m.npz", betas)
    shaped = a["v_template"] + a["shapedirs"][:, :, :10] @ betas
    np.testing.assert_allclose(b.positions, shaped, atol=1e-6)
    np.testing.assert_allclose(b.rest_joints, a["J_regressor"] @ shaped, atol=1e-5)  # pelvis not moved
    assert b.parents == list(PARENTS)
    top = np.sort(a["weights"], 1)[:, ::-1][:, :4]  # the 4 largest, renormalised
    np.testing.assert_allclose(np.sort(b.skin_weights, 1)[:, ::-1], top / top.sum(1, keepdims=True), atol=1e-6)
    assert np.all(a["weights"][np.arange(60)[:, None], b.skin_indices.astype(int)] == top)


@pytest.mark.parametrize("override, message", [
    ({"J_regressor": None}, r"lacks \['J_regressor'\]"),
    ({"weights": np.ones((60, 22)) / 22}, r"`weights` has shape \(60, 22\), expected \(60, 52\)"),
    ({"kintree_table": np.stack([np.arange(-1, 51), np.arange(52)])}, "is not the SMPL-H tree"),
])
def test_bad_files_name_the_fault(tmp_path, override, message):
    random_smplh(tmp_path / "bad.npz", **override)
    with pytest.raises(SmplhError, match=message):
        read_smplh(tmp_path / "bad.npz")
    with pytest.raises(SmplhError, match="not found"):
        read_smplh(tmp_path / "absent.npz")


def test_training_bodies(tmp_path, capsys):
    random_smplh(tmp_path / "m.npz", n=80)
    v, info = bodies.training_body("babel", "public/models/body.bin", 32, str(tmp_path / "m.npz"))
    assert info["loss_body"] == "smplh" and v.positions.shape[0] <= 32
    j, info = bodies.training_body("babel", "public/models/body.bin", 32, None)
    assert info["loss_body"] == "joints" and "JOINT-POSITION" in info["note"]
    # the fallback's "vertices" are exactly the FK joint positions of the first 22 joints
    g = torch.Generator().manual_seed(2)
    frames = torch.cat((rot.matrix_to_rot6d(rot.axis_angle_to_matrix(0.5 * torch.randn(3, 52, 3, generator=g)))
                        .reshape(3, -1), torch.randn(3, 3, generator=g)), -1)
    pts = j(frames)
    _, p = kinematics.forward_kinematics(j.rest_joints, j.parents, rot.rot6d_to_matrix(
        frames[:, :22 * 6].reshape(3, 22, 6)), frames[:, 312:])
    torch.testing.assert_close(pts, p, atol=1e-5, rtol=0)
    d, info = bodies.training_body("bandai-namco", "public/models/body.bin", 32, None)
    assert info["loss_body"] == "body.bin" and isinstance(d, losses.BodyVertices) and d.positions.shape[0] == 32
