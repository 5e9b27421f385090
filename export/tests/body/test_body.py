"""The committed open body asset and the body.bin reader/writer."""

import hashlib

import numpy as np
import pytest
import torch

from export.body import build as B
from export.body.asset import BodyAsset, load_body, parse_body, write_body
from export.geometry import kinematics, rotations as R
from export.geometry.skeleton import JOINT_INDEX as J, JOINT_NAMES, PARENTS

BODY = B.OUT


@pytest.fixture(scope="module")
def body() -> BodyAsset:
    return load_body(BODY)


def test_committed_asset_skeleton_and_counts(body):
    assert body.joint_names == JOINT_NAMES and body.parents == PARENTS
    assert body.rest_joints.shape == (52, 3) and body.rest_joints.dtype == np.float32
    n = body.positions.shape[0]
    assert n >= 10_000 and body.normals.shape == (n, 3) and body.faces.shape[1] == 3
    assert body.faces.dtype == np.uint32 and int(body.faces.max()) < n
    assert body.skin_indices.dtype == np.uint16 and int(body.skin_indices.max()) < 52
    assert np.abs(body.skin_weights.sum(1) - 1).max() < 1e-5 and (body.skin_weights >= 0).all()
    assert len(np.unique(body.faces)) == n  # every vertex is used by a face (no helper geometry)


def test_committed_asset_header_licence_and_source(body):
    h = body.header
    assert h["format"] == "multiact-body" and h["version"] == 1
    assert h["license"] == "CC0-1.0" and "MakeHuman" in h["notice"] and "CC0" in h["notice"]
    assert h["source"]["package"] == "anny" and h["source"]["version"] == "0.6.2"
    assert h["source"]["sha256"] == B.WHEEL_SHA256 and B.FILES["mesh"] in h["source"]["files"]
    assert h["units"] == "m" and h["up"] == "+Y" and h["forward"] == "+Z" and h["influences"] == 4
    assert h["num_vertices"] == body.positions.shape[0] and h["num_faces"] == body.faces.shape[0]


def test_t_pose_geometry(body):
    j, v = body.rest_joints, body.positions
    assert np.abs(j[0]).max() < 1e-6  # pelvis at the body-frame origin
    height = v[:, 1].max() - v[:, 1].min()
    assert 1.6 < height < 1.75
    assert -1.0 < v[:, 1].min() < -0.8  # feet about a pelvis height below the origin
    for side, sx in (("left", 1), ("right", -1)):
        chain = j[[J[f"{side}_shoulder"], J[f"{side}_elbow"], J[f"{side}_wrist"], J[f"{side}_middle1"],
                   J[f"{side}_middle3"]]]
        d = np.diff(chain, axis=0)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        assert (d[:, 0] * sx > 0.999).all(), f"{side} arm/hand not along {sx:+d}x: {d}"  # horizontal, straight
        for finger in ("index", "middle", "ring", "pinky"):  # fingers extended along the arm axis
            f = j[[J[f"{side}_{finger}{k}"] for k in (1, 2, 3)]]
            df = np.diff(f, axis=0)
            df /= np.linalg.norm(df, axis=1, keepdims=True)
            assert (df[:, 0] * sx > 0.999).all(), f"{side} {finger} not along {sx:+d}x"
        leg = j[[J[f"{side}_hip"], J[f"{side}_knee"], J[f"{side}_ankle"]]]
        dl = np.diff(leg, axis=0)
        dl /= np.linalg.norm(dl, axis=1, keepdims=True)
        assert (dl[:, 1] < -0.999).all(), f"{side} leg not straight down: {dl}"
        # palm faces down: wrist->middle1 x (index1 - pinky1) for the left hand (flipped for the right)
        n = np.cross(j[J[f"{side}_middle1"]] - j[J[f"{side}_wrist"]], j[J[f"{side}_index1"]] - j[J[f"{side}_pinky1"]])
        n = n / np.linalg.norm(n) * sx
        assert n[1] < -0.95, f"{side} palm normal {n}"
    assert j[J["head"], 1] > j[J["neck"], 1] > j[J["spine3"], 1] > 0  # upright
    assert (v[:, 2].max() > 0.1) and j[J["left_foot"], 2] > j[J["left_ankle"], 2]  # toes forward (+Z)


def test_normals_outward_and_faces_ccw(body):
    v, f = body.positions.astype(np.float64), body.faces.astype(np.int64)
    assert B.signed_volume(v, f) > 0.03  # closed-ish body volume with outward orientation (m^3)
    assert np.abs(np.linalg.norm(body.normals, axis=1) - 1).max() < 1e-4
    # normals agree with the face winding
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    agree = (np.einsum("ij,ij->i", fn, body.normals[f[:, 0]]) > 0).mean()
    assert agree > 0.97
    # at the top of the head the normal points up, at the toes forward
    assert body.normals[np.argmax(v[:, 1]), 1] > 0.8


def test_skinning_follows_the_bones(body):
    # a rotated left forearm moves only vertices weighted to the left arm chain
    rots = np.tile(np.eye(3), (52, 1, 1))
    rots[J["left_elbow"]] = R.rot_z(np.array(1.2))
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float64))  # noqa: E731
    g, p = kinematics.forward_kinematics(t(body.rest_joints), PARENTS, t(rots), torch.zeros(3, dtype=torch.float64))
    v = kinematics.lbs(kinematics.skinning_transforms(g, p, t(body.rest_joints)), t(body.positions),
                       torch.from_numpy(body.skin_indices.astype(np.int64)), t(body.skin_weights)).numpy()
    moved = np.linalg.norm(v - body.positions, axis=1) > 1e-6
    assert moved.sum() > 300
    assert (body.positions[moved, 0] > 0.2).all()  # only the left arm region moves
    wrist_rest = body.rest_joints[J["left_wrist"]]
    hand = np.linalg.norm(body.positions - wrist_rest, axis=1) < 0.03
    assert v[hand, 1].mean() > body.positions[hand, 1].mean() + 0.15  # the hand went up


def test_write_load_round_trip_and_errors(body, tmp_path):
    small = BodyAsset(joint_names=body.joint_names, parents=body.parents, rest_joints=body.rest_joints,
                      positions=body.positions[:3], normals=body.normals[:3],
                      faces=np.array([[0, 1, 2]], dtype=np.uint32), skin_indices=body.skin_indices[:3],
                      skin_weights=body.skin_weights[:3], header={"source": {}, "license": "CC0-1.0", "notice": "n"})
    path = tmp_path / "b.bin"
    data = write_body(path, small)
    assert data[:4] == b"MABD" and int.from_bytes(data[8:12], "little") % 4 == 0
    back = load_body(path)
    for name in ("rest_joints", "positions", "normals", "faces", "skin_indices", "skin_weights"):
        assert np.array_equal(getattr(back, name), getattr(small, name)), name
    with pytest.raises(ValueError, match="bodyasset: .*not a body asset"):
        parse_body(b"XXXX" + data[4:])
    bad = BodyAsset(**{**small.__dict__, "skin_weights": small.skin_weights * 2})
    with pytest.raises(ValueError, match="bodyasset: skin_weights rows must sum to 1"):
        write_body(tmp_path / "c.bin", bad)
    bad = BodyAsset(**{**small.__dict__, "faces": np.array([[0, 1, 3]], dtype=np.uint32)})
    with pytest.raises(ValueError, match="bodyasset: faces index 3 out of range"):
        write_body(tmp_path / "d.bin", bad)


def test_wheel_checksum_is_enforced(tmp_path):
    fake = tmp_path / B.WHEEL_NAME
    fake.write_bytes(b"not the wheel")
    with pytest.raises(ValueError, match="body: sha256 of .* expected the pinned"):
        B.verify_wheel(fake)


@pytest.mark.skipif(not (B.CACHE / B.WHEEL_NAME).exists(), reason="anny wheel not cached (python -m export body fetches it)")
def test_rebuild_reproduces_committed_asset(tmp_path):
    out = tmp_path / "body.bin"
    B.main(["--out", str(out), "--wheel", str(B.CACHE / B.WHEEL_NAME)])
    assert hashlib.sha256(out.read_bytes()).hexdigest() == hashlib.sha256(BODY.read_bytes()).hexdigest()
