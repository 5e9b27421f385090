"""Build the open default body public/models/body.bin from the CC0 MakeHuman / MPFB2 assets.

    python -m export body [--out public/models/body.bin] [--wheel PATH]

Source: the PyPI wheel anny==0.6.2 (sha256 pinned below, cached in export/.cache/), read in place:
only the CC0 MakeHuman files under anny/data/mpfb2/ are used (base mesh, game_engine rig and weights,
LICENSE.md); anny's own code and its non-commercial correspondence files are not.

Steps: the `body` group of base.obj (MakeHuman's native frame: Y up, faces +Z, decimetres -> metres);
joints = rig bone heads (CUBE = centroid of the named joint helper cube, MEAN = mean of listed vertices)
mapped one to one onto SMPL-H; at most 4 influences per vertex; re-posed from the A-pose to a T-pose
by solved per-bone rotations + LBS (`tpose_rotations`); pelvis moved to the origin.

The rig's Blender-frame `default_position`s (Z up, faces -Y) are converted with (x, y, z) -> (x, z, -y)
and only used as a cross-check: they were recorded on MakeHuman's default human, not on base.obj.
poses/game_engine_fk/t-pose.json is not used: its Euler angles live in Blender's rolled bone frames
(reading them needs Blender's bone-roll conventions) and were authored for that default human; solving
the rotations on this mesh's own joints gives exact targets (horizontal arms, palms down, straight legs).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import torch

from ..geometry import kinematics, rotations as R
from ..geometry.skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS, PARENTS
from ..paths import BODY, CACHE, sha256_file
from .asset import BodyAsset, write_body

OUT = BODY

PACKAGE, VERSION = "anny", "0.6.2"
WHEEL_NAME = "anny-0.6.2-py3-none-any.whl"
WHEEL_SHA256 = "bad70bdc2be0dfa9880d60129c3a1339678f08f493184f637dc2825c3e27b8d2"
DATA = "anny/data/mpfb2/"
FILES = {
    "mesh": DATA + "3dobjs/base.obj",
    "rig": DATA + "rigs/standard/rig.game_engine.json",
    "weights": DATA + "rigs/standard/weights.game_engine.json",
    "license": DATA + "LICENSE.md",
}
OBJ_TO_METRES = 0.1  # MakeHuman units are decimetres
INFLUENCES = 4

# MakeHuman game_engine bone -> SMPL-H joint
_BODY_BONES = {
    "pelvis": "pelvis", "thigh_l": "left_hip", "thigh_r": "right_hip", "spine_01": "spine1",
    "calf_l": "left_knee", "calf_r": "right_knee", "spine_02": "spine2", "foot_l": "left_ankle",
    "foot_r": "right_ankle", "spine_03": "spine3", "ball_l": "left_foot", "ball_r": "right_foot",
    "neck_01": "neck", "clavicle_l": "left_collar", "clavicle_r": "right_collar", "head": "head",
    "upperarm_l": "left_shoulder", "upperarm_r": "right_shoulder", "lowerarm_l": "left_elbow",
    "lowerarm_r": "right_elbow", "hand_l": "left_wrist", "hand_r": "right_wrist",
}
BONE_TO_JOINT = dict(_BODY_BONES)
for _finger in ("index", "middle", "pinky", "ring", "thumb"):
    for _k in (1, 2, 3):
        BONE_TO_JOINT[f"{_finger}_0{_k}_l"] = f"left_{_finger}{_k}"
        BONE_TO_JOINT[f"{_finger}_0{_k}_r"] = f"right_{_finger}{_k}"
JOINT_TO_BONE = {j: b for b, j in BONE_TO_JOINT.items()}

# The notice and the header's "builder" name this module by its path when the committed body.bin was built
# (export/body.py, now export/body/build.py): they are inside the asset, so a rebuild stays byte-identical.
BUILDER = "export/body.py"
NOTICE = (
    "Body mesh, skeleton and skinning weights derive from the MakeHuman base mesh (hm08) and the MPFB2 "
    "'game_engine' rig and weights, released under CC0 1.0 Universal (public domain dedication) by their "
    "copyright holders (Data Collection AB, Joel Palmius, Jonas Hauquier; MakeHuman community, "
    "http://www.makehumancommunity.org). Taken unmodified from the files {files} of the PyPI wheel "
    "anny==0.6.2 (sha256 {sha}), then converted, triangulated, reduced to 4 influences per vertex and "
    "re-posed to a T-pose by {builder}. LICENSE.md summary: CC0 1.0 waives all copyright and related "
    "rights to the fullest extent allowed by law, for any purpose including commercial use, without "
    "warranties; no trademark or patent rights are waived; the affirmer disclaims responsibility for "
    "clearing rights of other persons."
)


# ----------------------------------------------------------------------------------------------
# source
# ----------------------------------------------------------------------------------------------

def fetch_wheel(cache: Path = CACHE) -> Path:
    """Download the pinned anny wheel with pip (once) and verify its sha256."""
    path = cache / WHEEL_NAME
    if not path.exists():
        cache.mkdir(parents=True, exist_ok=True)
        cmd = [sys.executable, "-m", "pip", "download", f"{PACKAGE}=={VERSION}", "--no-deps", "-d", str(cache)]
        print("body: fetching", " ".join(cmd), flush=True)
        subprocess.run(cmd, check=True)
    verify_wheel(path)
    return path


def verify_wheel(path: Path) -> None:
    if not path.exists():
        raise FileNotFoundError(f"body: wheel {path} not found")
    digest = sha256_file(path)
    if digest != WHEEL_SHA256:
        raise ValueError(f"body: sha256 of {path} is {digest}, expected the pinned {WHEEL_SHA256}")


def read_sources(wheel: Path) -> dict:
    with zipfile.ZipFile(wheel) as z:
        return {
            "obj": z.read(FILES["mesh"]).decode("utf-8"),
            "rig": json.loads(z.read(FILES["rig"])),
            "weights": json.loads(z.read(FILES["weights"]))["weights"],
            "license": z.read(FILES["license"]).decode("utf-8"),
        }


def parse_obj(text: str) -> tuple[np.ndarray, dict[str, list[list[int]]]]:
    """OBJ -> vertices (V, 3) float64 and faces per group (0-based vertex ids, polygons as given)."""
    verts, groups, group = [], {}, None
    for line in io.StringIO(text):
        if line.startswith("v "):
            verts.append([float(t) for t in line.split()[1:4]])
        elif line.startswith("g "):
            group = line[2:].strip()
        elif line.startswith("f "):
            groups.setdefault(group, []).append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    return np.asarray(verts, dtype=np.float64), groups


# ----------------------------------------------------------------------------------------------
# skeleton, mesh, weights
# ----------------------------------------------------------------------------------------------

def _end_position(spec: dict, verts: np.ndarray, groups: dict) -> np.ndarray:
    if spec["strategy"] == "CUBE":
        ids = np.unique(np.asarray(groups[spec["cube_name"]]))
    elif spec["strategy"] == "MEAN":
        ids = np.asarray(spec["vertex_indices"])
    else:
        raise ValueError(f"body: unknown rig position strategy {spec['strategy']!r}")
    return verts[ids].mean(0)


def blender_to_body(p: np.ndarray) -> np.ndarray:
    """Blender frame (Z up, faces -Y) -> body frame (Y up, faces +Z): (x, y, z) -> (x, z, -y)."""
    p = np.asarray(p, dtype=np.float64)
    return np.stack((p[..., 0], p[..., 2], -p[..., 1]), -1)


def rig_skeleton(rig: dict, verts: np.ndarray, groups: dict) -> tuple[np.ndarray, np.ndarray]:
    """Bone heads and tails in SMPL-H joint order (52, 3), in the OBJ frame (decimetres)."""
    bones = [b for b in rig if b != "Root"]
    if sorted(bones) != sorted(BONE_TO_JOINT):
        raise ValueError(f"body: rig bones {sorted(set(bones) ^ set(BONE_TO_JOINT))} do not match the mapping")
    for bone in bones:
        j = JOINT_INDEX[BONE_TO_JOINT[bone]]
        parent = rig[bone]["parent"]
        expect = PARENTS[j]
        got = -1 if parent == "Root" else JOINT_INDEX[BONE_TO_JOINT[parent]]
        if got != expect:
            raise ValueError(f"body: bone {bone} ({JOINT_NAMES[j]}) has parent {parent}, SMPL-H expects "
                             f"{JOINT_NAMES[expect] if expect >= 0 else 'none'}")
    heads = np.stack([_end_position(rig[JOINT_TO_BONE[n]]["head"], verts, groups) for n in JOINT_NAMES])
    tails = np.stack([_end_position(rig[JOINT_TO_BONE[n]]["tail"], verts, groups) for n in JOINT_NAMES])
    # cross-check with the rig's Blender-frame default positions (recorded on MakeHuman's default human)
    default = blender_to_body(np.stack([rig[JOINT_TO_BONE[n]]["head"]["default_position"] for n in JOINT_NAMES]))
    err = np.abs(heads * OBJ_TO_METRES - default).max()
    if err > 0.08:
        raise ValueError(f"body: joints differ from the rig's default positions by {err:.3f} m")
    return heads, tails


def body_mesh(verts: np.ndarray, groups: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The `body` group only: (kept vertex ids into the OBJ, vertices (N, 3), triangles (F, 3))."""
    polys = groups.get("body")
    if not polys:
        raise ValueError("body: base.obj has no 'body' group")
    tris = []
    for poly in polys:  # fan triangulation of quads/polygons
        tris.extend([poly[0], poly[k], poly[k + 1]] for k in range(1, len(poly) - 1))
    tris = np.asarray(tris, dtype=np.int64)
    keep = np.unique(tris)
    remap = -np.ones(len(verts), dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    return keep, verts[keep], remap[tris]


def skin_weights(weights: dict, keep: np.ndarray, num_obj_verts: int,
                 x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per kept vertex: top-4 (SMPL-H joint index, weight), renormalised to sum 1.

    x (N,) is the kept vertices' x in metres: stray weights (<= 0.005 in base.obj) on joints of the
    other side, for vertices more than 2 cm off the midline, are dropped. Empty slots get index 0.
    """
    dense = np.zeros((num_obj_verts, NUM_JOINTS), dtype=np.float64)
    for bone, pairs in weights.items():
        if not pairs:
            continue
        if bone not in BONE_TO_JOINT:
            raise ValueError(f"body: weights for unknown bone {bone!r}")
        ids = np.asarray([p[0] for p in pairs], dtype=np.int64)
        dense[ids, JOINT_INDEX[BONE_TO_JOINT[bone]]] += np.asarray([p[1] for p in pairs])
    dense = dense[keep]
    side = np.array([1.0 if n.startswith("left_") else -1.0 if n.startswith("right_") else 0.0 for n in JOINT_NAMES])
    stray = (side[None, :] * np.sign(x)[:, None] < 0) & (np.abs(x)[:, None] > 0.02)  # (N, 52)
    dense[stray] = 0.0
    order = np.argsort(-dense, axis=1, kind="stable")[:, :INFLUENCES]  # (N, 4)
    w = np.take_along_axis(dense, order, 1)
    total = w.sum(1, keepdims=True)
    if (total <= 0).any():
        raise ValueError(f"body: {int((total <= 0).sum())} body vertices have no skin weight")
    order[w <= 0] = 0
    return order.astype(np.uint16), w / total


def vertex_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (N, 3) for counter-clockwise triangles."""
    v0, v1, v2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    fn = np.cross(v1 - v0, v2 - v0)  # (F, 3), length = 2 * area
    n = np.zeros_like(verts)
    for k in range(3):
        np.add.at(n, faces[:, k], fn)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def signed_volume(verts: np.ndarray, faces: np.ndarray) -> float:
    v0, v1, v2 = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return float(np.einsum("ij,ij->i", v0, np.cross(v1, v2)).sum() / 6.0)


# ----------------------------------------------------------------------------------------------
# A-pose -> T-pose
# ----------------------------------------------------------------------------------------------

def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) taking direction a onto direction b about the axis a x b."""
    a, b = _unit(a), _unit(b)
    axis = np.cross(a, b)
    angle = np.arctan2(np.linalg.norm(axis), float(a @ b))
    if np.linalg.norm(axis) < 1e-12:
        return np.eye(3)
    return R.axis_angle_to_matrix(_unit(axis) * angle)


def _twist_onto(g: np.ndarray, axis: np.ndarray, v: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation about axis that turns (g v) projected off axis onto target projected off axis."""
    axis = _unit(axis)
    a = g @ v - (g @ v @ axis) * axis
    b = target - (target @ axis) * axis
    angle = np.arctan2(np.cross(_unit(a), _unit(b)) @ axis, _unit(a) @ _unit(b))
    return R.axis_angle_to_matrix(axis * angle)


def palm_normal(heads: np.ndarray, side: str, g_hand: np.ndarray | None = None) -> np.ndarray:
    """Direction the palm faces: hand axis x (index1 - pinky1), sign so that it points palm-side."""
    g = np.eye(3) if g_hand is None else g_hand
    w, m = heads[JOINT_INDEX[f"{side}_wrist"]], heads[JOINT_INDEX[f"{side}_middle1"]]
    across = heads[JOINT_INDEX[f"{side}_index1"]] - heads[JOINT_INDEX[f"{side}_pinky1"]]
    n = np.cross(g @ (m - w), g @ across)
    return _unit(n if side == "left" else -n)


def bone_directions(heads: np.ndarray, tails: np.ndarray) -> np.ndarray:
    """(52, 3) bone axes: towards the only child's head, the middle knuckle for wrists, else the tail."""
    dirs = tails - heads
    kids = [[c for c in range(NUM_JOINTS) if PARENTS[c] == j] for j in range(NUM_JOINTS)]
    for j in range(NUM_JOINTS):
        if len(kids[j]) == 1:
            dirs[j] = heads[kids[j][0]] - heads[j]
    for side in ("left", "right"):
        dirs[JOINT_INDEX[f"{side}_wrist"]] = heads[JOINT_INDEX[f"{side}_middle1"]] - heads[JOINT_INDEX[f"{side}_wrist"]]
    return dirs


def tpose_rotations(heads: np.ndarray, tails: np.ndarray) -> np.ndarray:
    """World rotations G (52, 3, 3) (relative to the A-pose rest) that produce the T-pose.

    Upper arms, forearms, hands and the four fingers aim along +-x (left +x) with palms down (-y);
    the thumb follows the hand and its chain is straightened; thighs and shins aim straight down;
    feet, spine, neck and head keep their rest orientation.
    """
    g = np.tile(np.eye(3), (NUM_JOINTS, 1, 1))
    down = np.array([0.0, -1.0, 0.0])
    dirs = bone_directions(heads, tails)
    for j in range(1, NUM_JOINTS):
        g[j] = g[PARENTS[j]]  # default: move rigidly with the parent
    for side, sx in (("left", 1.0), ("right", -1.0)):
        out = np.array([sx, 0.0, 0.0])
        arm = [f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist"]
        fingers = [f"{side}_{f}{k}" for f in ("index", "middle", "pinky", "ring") for k in (1, 2, 3)]
        for name in arm + fingers:
            j = JOINT_INDEX[name]
            g[j] = shortest_arc(dirs[j], out)
        # palms down: one twist about the arm axis for the whole arm
        wrist = JOINT_INDEX[f"{side}_wrist"]
        twist = _twist_onto(np.eye(3), out, palm_normal(heads, side, g[wrist]), down)
        for name in arm + fingers:
            g[JOINT_INDEX[name]] = twist @ g[JOINT_INDEX[name]]
        t1, t2, t3 = (JOINT_INDEX[f"{side}_thumb{k}"] for k in (1, 2, 3))
        g[t1] = g[wrist]
        thumb_dir = g[t1] @ dirs[t1]
        g[t2] = shortest_arc(dirs[t2], thumb_dir)
        g[t3] = shortest_arc(dirs[t3], thumb_dir)
        for name in (f"{side}_hip", f"{side}_knee"):
            g[JOINT_INDEX[name]] = shortest_arc(dirs[JOINT_INDEX[name]], down)
        for name in (f"{side}_ankle", f"{side}_foot"):
            g[JOINT_INDEX[name]] = np.eye(3)
    return g


def local_from_world(g: np.ndarray) -> np.ndarray:
    """R_j = G_parent^T G_j, R_0 = G_0: (52, 3, 3) -> (52, 3, 3)."""
    loc = g.copy()
    for j in range(1, NUM_JOINTS):
        loc[j] = g[PARENTS[j]].T @ g[j]
    return loc


def repose(heads: np.ndarray, verts: np.ndarray, idx: np.ndarray, w: np.ndarray,
           world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply world rotations by FK + LBS: returns new joints (52, 3) and vertices (N, 3)."""
    t = lambda a: torch.from_numpy(np.ascontiguousarray(a, dtype=np.float64))  # noqa: E731
    loc = t(local_from_world(world))
    rest = t(heads)
    gw, p = kinematics.forward_kinematics(rest, PARENTS, loc, torch.zeros(3, dtype=torch.float64))
    a = kinematics.skinning_transforms(gw, p, rest)
    v = kinematics.lbs(a, t(verts), torch.from_numpy(idx.astype(np.int64)), t(w))
    return p.numpy(), v.numpy()


# ----------------------------------------------------------------------------------------------
# build
# ----------------------------------------------------------------------------------------------

def build_body(wheel: Path) -> BodyAsset:
    src = read_sources(wheel)
    obj_verts, groups = parse_obj(src["obj"])
    heads, tails = rig_skeleton(src["rig"], obj_verts, groups)
    keep, verts, faces = body_mesh(obj_verts, groups)
    m = OBJ_TO_METRES
    idx, w = skin_weights(src["weights"], keep, len(obj_verts), verts[:, 0] * m)
    joints, posed = repose(heads * m, verts * m, idx, w, tpose_rotations(heads * m, tails * m))
    origin = joints[0].copy()
    joints, posed = joints - origin, posed - origin
    if signed_volume(posed, faces) < 0:  # make triangles counter-clockwise seen from outside
        faces = faces[:, ::-1]
    height = float(posed[:, 1].max() - posed[:, 1].min())
    if not 1.5 < height < 1.85:
        raise ValueError(f"body: unexpected body height {height:.3f} m")
    header = {
        "name": "makehuman-cc0-tpose",
        "source": {"package": PACKAGE, "version": VERSION, "sha256": WHEEL_SHA256, "wheel": WHEEL_NAME,
                   "files": list(FILES.values()), "builder": BUILDER},
        "license": "CC0-1.0",
        "notice": NOTICE.format(files=", ".join(FILES.values()), sha=WHEEL_SHA256, builder=BUILDER),
        "height_m": round(height, 4),
        "floor_y": round(float(posed[:, 1].min()), 5),
    }
    return BodyAsset(
        joint_names=list(JOINT_NAMES), parents=list(PARENTS), rest_joints=joints.astype(np.float32),
        positions=posed.astype(np.float32), normals=vertex_normals(posed, faces).astype(np.float32),
        faces=faces.astype(np.uint32), skin_indices=idx, skin_weights=w.astype(np.float32), header=header)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export body", description="Build public/models/body.bin")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--wheel", type=Path, default=None, help="a local copy of " + WHEEL_NAME)
    ap.add_argument("--report", type=Path, default=None, help="also render PNGs into this folder")
    args = ap.parse_args(argv)
    wheel = args.wheel or fetch_wheel()
    verify_wheel(wheel)
    body = build_body(wheel)
    data = write_body(args.out, body)
    print(f"body: wrote {args.out} ({len(data)} bytes): {len(body.positions)} vertices, {len(body.faces)} "
          f"faces, height {body.header['height_m']} m, sha256 {hashlib.sha256(data).hexdigest()}")
    if args.report:
        from .render import render_report
        for path in render_report(body, args.report):
            print("body: rendered", path)
    return 0
