"""Shared test vectors for the TypeScript side (docs/contracts.md, "Shared test vectors").

    python -m export fixtures                 # writes all four files under tests/fixtures/
    python -m export fixtures rotations canonicalize

Everything is seeded and computed in float64, so a regeneration reproduces the committed files.
fk_skin.json and finish.json need the body asset public/models/body.bin (python -m export body);
finish.json is motion finishing on constructed motions (export/finishing/fixture.py).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
from pathlib import Path

import torch

from ..geometry import canonicalize as canon
from ..geometry import frame, kinematics, rotations as R
from ..body.asset import load_body
from ..paths import BODY, FIXTURES, REPO

FIXTURE_DIR, BODY_PATH = FIXTURES, BODY
F64 = torch.float64
NAMES = ("rotations", "canonicalize", "fk_skin", "finish")


def _unit(v: torch.Tensor) -> torch.Tensor:
    return v / v.norm(dim=-1, keepdim=True)


def _lists(x: torch.Tensor) -> list:
    return x.to(F64).tolist()


def rotation_inputs(n_random: int = 40, seed: int = 20230207) -> torch.Tensor:
    """64 axis-angle vectors: known values, angles near 0, angles near pi, random rotations."""
    g = torch.Generator().manual_seed(seed)
    h = math.pi / 2
    known = torch.tensor([
        [0.0, 0.0, 0.0], [h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, h],
        [-math.pi / 4, 0.0, 0.0], [0.0, 0.0, -2.0], [1.0, 1.0, 0.0], [0.3, -0.2, 0.1],
    ], dtype=F64)
    # generic axes (not axis-aligned) so that no output sits on a branch cut
    small = torch.tensor([1e-12, 1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2], dtype=F64)
    near_pi = math.pi - torch.tensor([1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.2], dtype=F64)
    axes = _unit(torch.randn(16, 3, generator=g, dtype=F64))
    edge = torch.cat((axes[:8] * small[:, None], axes[8:] * near_pi[:, None]))
    q = _unit(torch.randn(n_random, 4, generator=g, dtype=F64))
    rand = R.matrix_to_axis_angle(R.quaternion_to_matrix(q))
    return torch.cat((known, edge, rand))


def rotations_fixture() -> dict:
    aa = rotation_inputs()
    m = R.axis_angle_to_matrix(aa)
    back = R.matrix_to_axis_angle(m)
    if (back - aa).abs().max() > 1e-8:
        raise AssertionError(f"fixtures: axis-angle round trip error {(back - aa).abs().max():.3g}")
    g = torch.Generator().manual_seed(7)
    raw = torch.randn(aa.shape[0], 6, generator=g, dtype=F64) * 2.0
    return {
        "n": int(aa.shape[0]),
        "axis_angle": _lists(aa),
        "matrix": _lists(m.reshape(-1, 9)),  # (n, 3, 3) -> (n, 9) row-major
        "quat": _lists(R.matrix_to_quaternion(m)),
        "rot6d": _lists(R.matrix_to_rot6d(m)),
        "euler_zyx": _lists(R.matrix_to_euler_zyx(m)),
        "rot6d_raw": _lists(raw),
        "rot6d_raw_matrix": _lists(R.rot6d_to_matrix(raw).reshape(-1, 9)),
    }


def motion_frames(t: int = 10, seed: int = 11) -> torch.Tensor:
    """A seeded 10-frame motion: upright-ish body turning and leaning, walking along a curve."""
    g = torch.Generator().manual_seed(seed)
    i = torch.arange(t, dtype=F64)
    euler = torch.stack((0.9 + 0.25 * i, 0.15 * torch.sin(0.8 * i), math.pi / 2 - 0.1 + 0.05 * torch.cos(i)), -1)
    r0 = R.euler_zyx_to_matrix(euler)  # (t, 3, 3) body frame -> world (Z up)
    local = R.axis_angle_to_matrix(0.4 * torch.randn(t, 51, 3, generator=g, dtype=F64))
    trans = torch.stack((0.5 + 0.1 * i, -0.2 + 0.05 * i * i / t, 0.9 + 0.02 * torch.sin(i)), -1)
    return frame.pack(torch.cat((r0[:, None], local), 1), trans)


def canonicalize_fixture(anchor: int = 6) -> dict:
    f = motion_frames()
    ff = canon.face_front(f, anchor)
    zr = canon.zero(f, anchor)
    return {
        "frames": _lists(f),
        "anchor": anchor,
        "face_front": {"C": _lists(ff.C.reshape(9)), "frames": _lists(ff.frames)},
        "zero": {"C": _lists(zr.C.reshape(9)), "frames": _lists(zr.frames)},
    }


def posed_frames() -> torch.Tensor:
    """3 frames: upright rest facing -Y; arms raised and a knee bent; a seeded random pose."""
    from ..geometry.skeleton import JOINT_INDEX as J

    up = R.rot_x(torch.tensor(math.pi / 2, dtype=F64))
    eye = torch.eye(3, dtype=F64)
    rots = eye.repeat(3, 52, 1, 1)
    rots[:, 0] = up
    rots[1, 0] = R.rot_z(torch.tensor(0.7, dtype=F64)) @ up
    rots[1, J["left_shoulder"]] = R.rot_z(torch.tensor(1.2, dtype=F64))
    rots[1, J["right_shoulder"]] = R.rot_z(torch.tensor(-0.6, dtype=F64)) @ R.rot_y(torch.tensor(0.5, dtype=F64))
    rots[1, J["left_elbow"]] = R.rot_y(torch.tensor(1.3, dtype=F64))
    rots[1, J["right_knee"]] = R.rot_x(torch.tensor(1.4, dtype=F64))
    rots[1, J["right_hip"]] = R.rot_x(torch.tensor(-0.9, dtype=F64))
    rots[1, J["left_index2"]] = R.rot_z(torch.tensor(1.0, dtype=F64))
    g = torch.Generator().manual_seed(5)
    rots[2, 1:] = R.axis_angle_to_matrix(0.5 * torch.randn(51, 3, generator=g, dtype=F64))
    rots[2, 0] = R.axis_angle_to_matrix(torch.tensor([1.2, 0.3, -0.8], dtype=F64))
    trans = torch.tensor([[0.0, 0.0, 0.95], [0.3, -0.4, 0.9], [-1.0, 2.0, 0.5]], dtype=F64)
    return frame.pack(rots, trans)


def fk_skin_fixture(body_path: Path = BODY_PATH, m: int = 50, seed: int = 3) -> dict:
    if not body_path.exists():
        raise FileNotFoundError(f"fixtures.fk_skin_fixture: body asset {body_path} is missing; "
                                "run python -m export body first")
    body = load_body(body_path)
    g = torch.Generator().manual_seed(seed)
    n = body.positions.shape[0]
    ids = torch.randperm(n, generator=g)[:m].sort().values
    rest = torch.from_numpy(body.rest_joints).to(F64)
    f = posed_frames()
    joints, verts = kinematics.skin_frames(
        f, rest, body.parents, torch.from_numpy(body.positions).to(F64),
        torch.from_numpy(body.skin_indices.astype("int64")), torch.from_numpy(body.skin_weights).to(F64), ids)
    return {
        "body_sha256": hashlib.sha256(body_path.read_bytes()).hexdigest(),
        "frames": _lists(f),
        "joints": _lists(joints),
        "vertex_ids": ids.tolist(),
        "vertices": _lists(verts),
    }


def build(name: str) -> dict:
    if name == "rotations":
        return rotations_fixture()
    if name == "canonicalize":
        return canonicalize_fixture()
    if name == "fk_skin":
        return fk_skin_fixture()
    if name == "finish":
        from ..finishing.fixture import finish_fixture
        return finish_fixture(BODY_PATH)
    raise ValueError(f"fixtures.build: unknown fixture {name!r}; expected one of {NAMES}")


def dumps(obj: dict) -> str:
    return json.dumps(obj, separators=(",", ":")) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export fixtures", description=__doc__.split("\n")[0])
    ap.add_argument("names", nargs="*", help=f"any of {', '.join(NAMES)} (default: all)")
    ap.add_argument("--out", type=Path, default=FIXTURE_DIR)
    args = ap.parse_args(argv)
    for name in args.names:
        if name not in NAMES:
            ap.error(f"unknown fixture {name!r}; expected any of {', '.join(NAMES)}")
    args.out.mkdir(parents=True, exist_ok=True)
    for name in args.names or NAMES:
        path = args.out / f"{name}.json"
        text = dumps(build(name))
        path.write_text(text)
        print(f"wrote {path.relative_to(REPO) if path.is_relative_to(REPO) else path} ({len(text)} bytes)")
    return 0
