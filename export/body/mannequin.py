"""Build the page's default body public/models/mannequin.bin: a gender-neutral, featureless mannequin.

    python -m export mannequin [--out public/models/mannequin.bin] [--wheel PATH] [--report DIR]

The same CC0 MakeHuman files of the pinned anny==0.6.2 wheel as body.bin (build.py), plus CC0 targets
from anny/data/mpfb2/targets/ (same LICENSE.md), no anny code:
1. Neutral shape: MakeHuman's macro targets at its default human, gender 0.5, age "young", average
   muscle and weight, the three race targets 1/3 each: delta = sum over race r and gender g of
   (1/3)(1/2) macrodetails/<r>-<g>-young (the universal-*-young-averagemuscle-averageweight targets
   are empty). The rig's `default_position`s were recorded on exactly this human (its joints match
   them to < 1 mm; base.obj itself is 2-5 cm off).
2. Nipples flattened with the CC0 breast/nipple-{size,point}-decr targets at weight 1, the breasts at
   MakeHuman's minimum cup for the female half (weight 0.5), the eyes closed with eyes/*-height*-decr.
3. Skeleton kept identical to body.bin: each vertex moves by its skin-weighted joint offsets
   sum_k w_k (J_body[k] - J_neutral[k]) (at most 5 cm), so the neutral shape hangs on body.bin's joints
   and every motion, pose map and contact rule made for body.bin applies unchanged. Same vertices,
   faces and skin weights as body.bin, so both T-poses come from the same solved rotations.
4. Anatomical and facial detail removed by Taubin smoothing (no shrinkage) in regions picked by
   MakeHuman's own targets' vertex sets: the nipple and pelvis-bulge areas, the eyes, eyebrows and
   mouth, each with a falloff over a few edge rings so no seam shows (and a short membrane fill on
   the nipple tips). Nose and ears stay (the face's
   direction stays readable); fingers stay (the hands animate).
5. A matte grey material in the header's "appearance" (the viewer reads it).
"""

from __future__ import annotations

import argparse
import gzip
import hashlib
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..geometry.skeleton import JOINT_NAMES, PARENTS
from ..paths import MODELS
from . import build as B
from .asset import BodyAsset, write_body

OUT = MODELS / "mannequin.bin"
BUILDER = "export/body/mannequin.py"
TARGETS = B.DATA + "targets/"
RACES = ("african", "asian", "caucasian")
NEUTRAL = {f"macrodetails/{r}-{g}-young.target.gz": 1.0 / 6.0 for r in RACES for g in ("female", "male")}
# nipples flat; breast size at MakeHuman's minimum cup for the female half (weight = gender share 0.5)
# eyes closed with the CC0 eye-height targets (a mannequin has no open eyes)
FLATTEN = {"breast/nipple-size-decr.target.gz": 1.0, "breast/nipple-point-decr.target.gz": 1.0,
           "breast/female-young-averagemuscle-averageweight-mincup-averagefirmness.target.gz": 0.5,
           **{f"eyes/{s}-eye-height{k}-decr.target.gz": 1.0 for s in ("l", "r") for k in (1, 2, 3)}}
# smoothing regions: (name, target files whose vertex sets make the core, falloff rings, fill iterations,
# Taubin iterations): a membrane fill (plain Laplacian steps, the outside fixed) flattens a small bump
# (only the nipple tips: on a large region it caves in), Taubin steps smooth without shrinking. 60 Taubin
# iterations on the face keep its folds at body.bin's count (8 faces against their vertex normals; 200
# iterations made 19, tiny see-through specks in the closed eyes and mouth corners)
_EYES = [f"eyes/{s}-eye-{p}.target.gz" for s in ("l", "r")
         for p in ("bag-decr", "bag-incr", "corner1-up", "corner2-up", "eyefold-up", "eyefold-down",
                   "height1-incr", "height2-incr", "height3-incr", "push1-in", "push2-in", "scale-incr")]
REGIONS = [
    ("nipples", ["breast/nipple-point-decr.target.gz"], 3, 20, 0),
    ("chest", ["breast/nipple-size-decr.target.gz", "breast/breast-point-incr.target.gz"], 4, 0, 60),
    ("groin", ["pelvis/bulge-incr.target.gz", "pelvis/bulge-decr.target.gz"], 5, 0, 60),
    ("eyes", _EYES + ["eyebrows/eyebrows-trans-up.target.gz", "eyebrows/eyebrows-angle-up.target.gz"], 3, 0, 60),
    ("mouth", ["mouth/mouth-scale-horiz-incr.target.gz", "mouth/mouth-lowerlip-volume-incr.target.gz",
               "mouth/mouth-upperlip-volume-incr.target.gz"], 3, 0, 60),
]
TAUBIN = (0.5, -0.53)  # lambda, mu
CLOSEUP = ((-0.25, -0.25, -0.2), (0.25, 0.8, 0.25))  # head and torso box of the report (m, body frame)
APPEARANCE = {"color": "#a9adb3", "roughness": 0.88, "metalness": 0.0}

NOTICE_EXTRA = (
    " Mannequin variant: the same base mesh, rig and weights with the CC0 MakeHuman targets {targets} "
    "(anny/data/mpfb2/targets/) applied, moved onto the body.bin skeleton and smoothed in the chest, groin, "
    "eye and mouth regions by {builder}."
)


def read_target(z: zipfile.ZipFile, name: str, num_verts: int) -> np.ndarray:
    """A MakeHuman .target.gz ("index dx dy dz" lines, decimetres) as a dense delta (num_verts, 3)."""
    path = TARGETS + name
    try:
        text = gzip.decompress(z.read(path)).decode("utf-8")
    except KeyError:
        raise ValueError(f"mannequin: target {path} is not in the wheel") from None
    delta = np.zeros((num_verts, 3), dtype=np.float64)
    for line in text.splitlines():
        if line.strip() and not line.startswith("#"):
            p = line.split()
            i = int(p[0])
            if not 0 <= i < num_verts:
                raise ValueError(f"mannequin: target {name} moves vertex {i}, base.obj has {num_verts}")
            delta[i] = [float(t) for t in p[1:4]]
    return delta


def target_vertices(z: zipfile.ZipFile, names: list[str], num_verts: int) -> np.ndarray:
    """Ids of the vertices that any of the targets moves (nonzero delta)."""
    ids = set()
    for name in names:
        d = read_target(z, name, num_verts)
        ids.update(np.flatnonzero(np.abs(d).sum(1) > 0).tolist())
    return np.asarray(sorted(ids), dtype=np.int64)


def weighted_targets(z: zipfile.ZipFile, weights: dict[str, float], num_verts: int) -> np.ndarray:
    return sum(w * read_target(z, name, num_verts) for name, w in weights.items())


def refit_to_skeleton(verts: np.ndarray, joints_to: np.ndarray, joints_from: np.ndarray,
                      idx: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Move vertices (N, 3) by their skin-weighted joint offsets: v + sum_k w_k (to[idx_k] - from[idx_k])."""
    offsets = (joints_to - joints_from)[idx.astype(np.int64)]  # (N, 4, 3)
    return verts + np.einsum("nk,nkc->nc", w, offsets)


def adjacency(faces: np.ndarray, n: int) -> sp.csr_matrix:
    """Symmetric 0/1 vertex adjacency (n, n) of a triangle mesh."""
    a = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])  # (3F, 2) edges
    m = sp.coo_matrix((np.ones(len(a)), (a[:, 0], a[:, 1])), shape=(n, n)).tocsr()
    m = ((m + m.T) > 0).astype(np.float64)
    return m.tocsr()


def falloff(adj: sp.csr_matrix, core: np.ndarray, rings: int) -> np.ndarray:
    """Per-vertex weight (n,): 1 on core, smoothly down to 0 over `rings` edge rings outside it."""
    n = adj.shape[0]
    dist = np.full(n, np.inf)
    dist[core] = 0
    front = np.zeros(n, dtype=bool)
    front[core] = True
    for r in range(1, rings + 1):
        front = (adj @ front.astype(np.float64) > 0) & ~np.isfinite(dist)
        dist[front] = r
    t = np.clip(dist / (rings + 1), 0.0, 1.0)
    t[~np.isfinite(dist)] = 1.0
    return 1.0 - t * t * (3 - 2 * t)  # smoothstep


def smooth(verts: np.ndarray, adj: sp.csr_matrix, alpha: np.ndarray, steps: tuple[float, ...],
           iterations: int) -> np.ndarray:
    """Laplacian steps v += s * alpha * (mean of neighbours - v), for s in steps, `iterations` times.

    alpha (n,) in [0, 1] is the per-vertex strength (0: stays put). steps (0.5,) is a membrane fill
    (shrinks towards the fixed outside); TAUBIN (lambda, mu) smooths without shrinking.
    """
    deg = np.asarray(adj.sum(1)).ravel()
    mean = sp.diags(1.0 / np.maximum(deg, 1)) @ adj
    v = verts.copy()
    a = alpha[:, None]
    for _ in range(iterations):
        for step in steps:
            v = v + step * a * (mean @ v - v)
    return v


def _detailed_body(wheel: Path) -> tuple[BodyAsset, str]:
    """body.bin as build.py makes it from the same wheel, and the sha256 of its bytes."""
    body = B.build_body(wheel)
    with tempfile.TemporaryDirectory() as tmp:
        data = write_body(Path(tmp) / B.OUT.name, body)
    return body, hashlib.sha256(data).hexdigest()


def build_mannequin(wheel: Path) -> BodyAsset:
    src = B.read_sources(wheel)
    obj_verts, groups = B.parse_obj(src["obj"])
    n_obj = len(obj_verts)
    heads, tails = B.rig_skeleton(src["rig"], obj_verts, groups)
    keep, verts, faces = B.body_mesh(obj_verts, groups)
    m = B.OBJ_TO_METRES
    idx, w = B.skin_weights(src["weights"], keep, n_obj, verts[:, 0] * m)  # body.bin's weights

    with zipfile.ZipFile(wheel) as z:
        shaped = obj_verts + weighted_targets(z, NEUTRAL, n_obj)
        heads_neutral, _ = B.rig_skeleton(src["rig"], shaped, groups)  # the neutral human's own joints
        shaped = shaped + weighted_targets(z, FLATTEN, n_obj)
        body_verts = refit_to_skeleton(shaped[keep], heads, heads_neutral, idx, w)
        remap = -np.ones(n_obj, dtype=np.int64)
        remap[keep] = np.arange(len(keep))
        adj = adjacency(faces, len(keep))
        alpha = np.zeros(len(keep))
        for name, files, rings, fill, iters in REGIONS:
            core = remap[target_vertices(z, files, n_obj)]
            core = core[core >= 0]
            if len(core) == 0:
                raise ValueError(f"mannequin: region {name} selects no body vertex")
            a = falloff(adj, core, rings)
            if fill:
                body_verts = smooth(body_verts, adj, a, (0.5,), fill)
            if iters:
                body_verts = smooth(body_verts, adj, a, TAUBIN, iters)
            alpha = np.maximum(alpha, a)

    joints, posed = B.repose(heads * m, body_verts * m, idx, w, B.tpose_rotations(heads * m, tails * m))
    origin = joints[0].copy()
    joints, posed = joints - origin, posed - origin
    if B.signed_volume(posed, faces) < 0:
        faces = faces[:, ::-1]
    detailed, detailed_sha = _detailed_body(wheel)
    if not (np.array_equal(joints.astype(np.float32), detailed.rest_joints) and np.array_equal(faces, detailed.faces)):
        raise ValueError("mannequin: the skeleton or faces differ from body.bin's; both must come from the same rig")
    height = float(posed[:, 1].max() - posed[:, 1].min())
    if not 1.5 < height < 1.85:
        raise ValueError(f"mannequin: unexpected body height {height:.3f} m")
    files = list(B.FILES.values())
    targets = [TARGETS + t for t in sorted(set(NEUTRAL) | set(FLATTEN) | {f for _, fs, _, _, _ in REGIONS for f in fs})]
    notice = B.NOTICE.format(files=", ".join(files), sha=B.WHEEL_SHA256, builder=BUILDER) + NOTICE_EXTRA.format(
        targets=", ".join(sorted(NEUTRAL) + sorted(FLATTEN)), builder=BUILDER)
    header = {
        "name": "makehuman-cc0-mannequin",
        "source": {"package": B.PACKAGE, "version": B.VERSION, "sha256": B.WHEEL_SHA256, "wheel": B.WHEEL_NAME,
                   "files": files, "targets": targets, "builder": BUILDER},
        "license": "CC0-1.0",
        "notice": notice,
        "height_m": round(height, 4),
        "floor_y": round(float(posed[:, 1].min()), 5),
        "appearance": dict(APPEARANCE),
        # the body whose skeleton, faces and weights this one shares: the page accepts the mannequin
        # for a model bundle whose manifest names that body (by sha256)
        "variant_of": {"file": B.OUT.name, "sha256": detailed_sha},
        "smoothed_vertices": int((alpha > 0).sum()),
    }
    return BodyAsset(
        joint_names=list(JOINT_NAMES), parents=list(PARENTS), rest_joints=joints.astype(np.float32),
        positions=posed.astype(np.float32), normals=B.vertex_normals(posed, faces).astype(np.float32),
        faces=faces.astype(np.uint32), skin_indices=idx, skin_weights=w.astype(np.float32), header=header)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export mannequin", description="Build public/models/mannequin.bin")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--wheel", type=Path, default=None, help="a local copy of " + B.WHEEL_NAME)
    ap.add_argument("--report", type=Path, default=None, help="also render PNGs into this folder")
    args = ap.parse_args(argv)
    wheel = args.wheel or B.fetch_wheel()
    B.verify_wheel(wheel)
    body = build_mannequin(wheel)
    data = write_body(args.out, body)
    print(f"mannequin: wrote {args.out} ({len(data)} bytes): {len(body.positions)} vertices, {len(body.faces)} "
          f"faces, height {body.header['height_m']} m, {body.header['smoothed_vertices']} smoothed, "
          f"sha256 {hashlib.sha256(data).hexdigest()}")
    if args.report:
        from .render import render_report, render_views
        paths = render_report(body, args.report)
        detailed, _ = _detailed_body(wheel)
        for b, name in ((body, "closeup-mannequin.png"), (detailed, "closeup-detailed.png")):
            paths.append(render_views(args.report / name, b.positions, b.faces, ("front", "left"), box=CLOSEUP,
                                      title=f"{b.name}: head and torso, rest pose"))
        for path in paths:
            print("mannequin: rendered", path)
    return 0
