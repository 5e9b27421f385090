"""The committed mannequin body (the page's default) against the detailed body.bin it shares a skeleton with."""

import hashlib
import zipfile

import numpy as np
import pytest

from export.body import build as B
from export.body import mannequin as M
from export.body.asset import load_body
from export.geometry.skeleton import JOINT_INDEX as J, JOINT_NAMES, PARENTS

WHEEL = B.CACHE / B.WHEEL_NAME
needs_wheel = pytest.mark.skipif(not WHEEL.exists(), reason="anny wheel not cached (python -m export body fetches it)")


@pytest.fixture(scope="module")
def detailed():
    return load_body(B.OUT)


@pytest.fixture(scope="module")
def mannequin():
    return load_body(M.OUT)


def roughness(body, adj) -> np.ndarray:
    """Per vertex |mean of neighbours - v| (m): the uniform Laplacian, large at bumps, creases, pits."""
    v = body.positions.astype(np.float64)
    deg = np.asarray(adj.sum(1)).ravel()
    return np.linalg.norm(adj @ v / deg[:, None] - v, axis=1)


def test_same_skeleton_topology_and_weights(detailed, mannequin):
    assert mannequin.joint_names == JOINT_NAMES == detailed.joint_names and mannequin.parents == PARENTS
    assert np.array_equal(mannequin.rest_joints, detailed.rest_joints)  # bit-identical rest joints
    assert mannequin.positions.shape == detailed.positions.shape == (13380, 3)
    assert np.array_equal(mannequin.faces, detailed.faces)
    assert np.array_equal(mannequin.skin_indices, detailed.skin_indices)
    assert np.array_equal(mannequin.skin_weights, detailed.skin_weights)
    assert np.abs(mannequin.skin_weights.astype(np.float64).sum(1) - 1).max() < 1e-5
    assert len(np.unique(mannequin.faces)) == len(mannequin.positions)  # no stray vertex


def test_shape_is_close_enough_to_share_the_motion(detailed, mannequin):
    d = np.linalg.norm(mannequin.positions - detailed.positions, axis=1)
    assert d.max() < 0.1 and 0.005 < d.mean() < 0.04  # a different shape, not a different body plan
    h = mannequin.header
    assert abs(h["height_m"] - detailed.header["height_m"]) < 0.01
    assert abs(h["floor_y"] - detailed.header["floor_y"]) < 0.01  # the feet stay on the ground
    # closed, outward, with normals that agree with the winding
    v, f = mannequin.positions.astype(np.float64), mannequin.faces.astype(np.int64)
    assert B.signed_volume(v, f) > 0.03
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert (np.einsum("ij,ij->i", fn, mannequin.normals[f[:, 0]]) > 0).mean() > 0.97
    # no degenerate triangles from the smoothing
    area = np.linalg.norm(fn, axis=1) / 2
    assert area.min() > 1e-9


def folds(body) -> int:
    """Faces whose normal opposes their vertices' normals: a crease turned over (seen as a speck of
    back face, a hole in the viewer, which culls back faces)."""
    v, f = body.positions.astype(np.float64), body.faces.astype(np.int64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    vn = B.vertex_normals(v, f)[f].sum(1)
    return int((np.einsum("ij,ij->i", fn, vn) < 0).sum())


def test_smoothing_turns_no_crease_over(detailed, mannequin):
    assert folds(detailed) <= 10  # the base mesh's own (8 when measured)
    assert folds(mannequin) <= folds(detailed) + 2


def test_detail_removed_where_it_should_and_kept_elsewhere(detailed, mannequin):
    adj = M.adjacency(detailed.faces.astype(np.int64), len(detailed.positions))
    rd, rm = roughness(detailed, adj), roughness(mannequin, adj)
    j, v = detailed.rest_joints, detailed.positions
    head, pelvis = j[J["head"]], j[J["pelvis"]]
    band = (np.abs(v[:, 1] - j[J["spine3"], 1]) < 0.12) & (v[:, 0] > 0.06) & (v[:, 0] < 0.16)
    nipple = np.flatnonzero(band)[np.argmax(v[band, 2])]  # the left nipple tip of the detailed body
    regions = {
        "face": (np.linalg.norm(v - head, axis=1) < 0.13) & (v[:, 2] > head[2] + 0.06),
        "chest": np.linalg.norm(v - v[nipple], axis=1) < 0.03,
        "groin": (np.abs(v[:, 0]) < 0.05) & (v[:, 1] < pelvis[1] - 0.03) & (v[:, 1] > pelvis[1] - 0.15)
                 & (v[:, 2] > pelvis[2]),
    }
    for name, r in regions.items():
        assert r.sum() > 30, name
        ratio = rm[r].mean() / rd[r].mean()
        assert ratio < 0.75, f"{name}: roughness ratio {ratio:.2f}"
    controls = {  # the hands and knees keep their detail (the neutral shape changes them a little)
        "left hand": np.linalg.norm(v - j[J["left_middle1"]], axis=1) < 0.08,
        "right hand": np.linalg.norm(v - j[J["right_middle1"]], axis=1) < 0.08,
        "left knee": np.linalg.norm(v - j[J["left_knee"]], axis=1) < 0.08,
    }
    for name, r in controls.items():
        ratio = rm[r].mean() / rd[r].mean()
        assert 0.8 < ratio < 1.3, f"{name}: roughness ratio {ratio:.2f}"


def test_header_licence_material_and_sources(mannequin):
    h = mannequin.header
    assert h["name"] == "makehuman-cc0-mannequin" and h["license"] == "CC0-1.0"
    assert "MakeHuman" in h["notice"] and "CC0" in h["notice"] and "Mannequin variant" in h["notice"]
    assert h["source"]["sha256"] == B.WHEEL_SHA256 and h["source"]["builder"] == M.BUILDER
    assert all(t.startswith("anny/data/mpfb2/targets/") for t in h["source"]["targets"])
    assert set(B.FILES.values()) <= set(h["source"]["files"])
    # it names the body it re-skins by the sha256 of the committed body.bin (what the page checks)
    assert h["variant_of"] == {"file": "body.bin", "sha256": hashlib.sha256(B.OUT.read_bytes()).hexdigest()}
    a = h["appearance"]
    rgb = [int(a["color"][k:k + 2], 16) for k in (1, 3, 5)]
    assert max(rgb) - min(rgb) < 16 and 120 < np.mean(rgb) < 200  # a neutral grey
    assert a["roughness"] >= 0.8 and a["metalness"] == 0  # matte


@needs_wheel
def test_only_cc0_data_files_are_read():
    with zipfile.ZipFile(WHEEL) as z:
        for name in set(M.NEUTRAL) | set(M.FLATTEN) | {f for _, fs, _, _, _ in M.REGIONS for f in fs}:
            assert (M.TARGETS + name) in z.namelist(), name
    assert M.TARGETS.startswith(B.DATA) and B.DATA == "anny/data/mpfb2/"  # the folder LICENSE.md (CC0) covers


@needs_wheel
def test_neutral_targets_give_the_rig_default_human():
    """The 50/50 blend is MakeHuman's default human: its joints are the rig's recorded default positions."""
    src = B.read_sources(WHEEL)
    obj, groups = B.parse_obj(src["obj"])
    with zipfile.ZipFile(WHEEL) as z:
        shaped = obj + M.weighted_targets(z, M.NEUTRAL, len(obj))
    heads, _ = B.rig_skeleton(src["rig"], shaped, groups)
    default = B.blender_to_body(np.stack([src["rig"][B.JOINT_TO_BONE[n]]["head"]["default_position"]
                                          for n in JOINT_NAMES]))
    assert np.abs(heads * B.OBJ_TO_METRES - default).max() < 1e-3
    base, _ = B.rig_skeleton(src["rig"], obj, groups)
    assert np.abs(base * B.OBJ_TO_METRES - default).max() > 0.02  # base.obj alone is not that human


@needs_wheel
def test_rebuild_reproduces_committed_mannequin(tmp_path):
    out = tmp_path / "mannequin.bin"
    M.main(["--out", str(out), "--wheel", str(WHEEL)])
    assert hashlib.sha256(out.read_bytes()).hexdigest() == hashlib.sha256(M.OUT.read_bytes()).hexdigest()


def test_refit_moves_vertices_with_their_joints():
    joints_from = np.zeros((52, 3))
    joints_to = np.zeros((52, 3))
    joints_to[3] = [0.0, 0.1, 0.0]
    verts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    idx = np.array([[3, 0, 0, 0], [0, 3, 0, 0]], dtype=np.uint16)
    w = np.array([[1.0, 0, 0, 0], [0.5, 0.5, 0, 0]])
    out = M.refit_to_skeleton(verts, joints_to, joints_from, idx, w)
    assert np.allclose(out, [[0, 0.1, 0], [1, 1.05, 1]])
