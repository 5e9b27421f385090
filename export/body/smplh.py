"""A user's SMPL-H model npz -> BodyAsset, by the same rules as the page's loader (src/core/smplh.ts).

Accepted: the AMASS/MANO "smplh" npz and the smplx-style npz (v_template (N,3), f (F,3), weights
(N,52), J_regressor (52,N), kintree_table (2,52), shapedirs (N,3,B), posedirs; extra keys ignored).
Rest shape = v_template + shapedirs . betas; rest joints = J_regressor @ rest shape (the pelvis is NOT
moved to the origin: an AMASS `trans` is added after the root turns about the rest pelvis, DESIGN §1);
skin weights keep the 4 largest per vertex, renormalised. The file is MPI-licensed: it is read where
the user keeps it and nothing derived from it is written.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry.skeleton import JOINT_NAMES, PARENTS
from .asset import INFLUENCES, NUM_JOINTS, BodyAsset, validate

KEYS = ("v_template", "f", "weights", "J_regressor", "kintree_table")


class SmplhError(ValueError):
    """An SMPL-H file that is missing, unreadable or not in an accepted layout."""


def _shape(a: np.ndarray, key: str, want: tuple, path: Path) -> None:
    if a.ndim != len(want) or any(w is not None and s != w for s, w in zip(a.shape, want)):
        raise SmplhError(f"smplh: {path} `{key}` has shape {a.shape}, expected {tuple('*' if w is None else w for w in want)}")


def _normals(pos: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = pos[faces[:, 0]], pos[faces[:, 1]], pos[faces[:, 2]]
    fn = np.cross(b - a, c - a)  # area-weighted face normals
    n = np.zeros_like(pos)
    for k in range(3):
        np.add.at(n, faces[:, k], fn)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 0, n / np.maximum(length, 1e-30), np.array([0.0, 1.0, 0.0]))


def read_smplh(path: str | Path, betas=None) -> BodyAsset:
    """The SMPL-H body of `path` (optionally shaped by betas) as a BodyAsset; SmplhError names the fault."""
    p = Path(path)
    if not p.is_file():
        raise SmplhError(f"smplh: SMPL-H file {p} not found")
    try:
        data = np.load(p, allow_pickle=False)
        arrays = {k: np.asarray(data[k]) for k in data.files if k in KEYS + ("shapedirs",)}
    except Exception as e:  # noqa: BLE001 - any read failure is a bad file
        raise SmplhError(f"smplh: cannot read {p} as npz: {e}") from e
    missing = [k for k in KEYS if k not in arrays]
    if missing:
        raise SmplhError(f"smplh: {p} lacks {missing} (an SMPL-H model npz has {list(KEYS)})")
    v = arrays["v_template"].astype(np.float64)
    _shape(v, "v_template", (None, 3), p)
    n = v.shape[0]
    _shape(arrays["f"], "f", (None, 3), p)
    _shape(arrays["weights"], "weights", (n, NUM_JOINTS), p)
    _shape(arrays["J_regressor"], "J_regressor", (NUM_JOINTS, n), p)
    kt = arrays["kintree_table"].astype(np.int64)
    _shape(kt, "kintree_table", (2, NUM_JOINTS), p)
    parents = [-1 if (x < 0 or x >= NUM_JOINTS) else int(x) for x in kt[0]]
    if list(kt[1]) != list(range(NUM_JOINTS)) or parents != list(PARENTS):
        raise SmplhError(f"smplh: {p} kintree_table is not the SMPL-H tree (parents {parents[:8]}...)")
    if betas is not None and len(betas):
        betas = np.asarray(betas, dtype=np.float64).reshape(-1)
        sd = arrays.get("shapedirs")
        if sd is None:
            raise SmplhError(f"smplh: betas given but {p} has no shapedirs")
        _shape(sd, "shapedirs", (n, 3, None), p)
        if len(betas) > sd.shape[2]:
            raise SmplhError(f"smplh: {len(betas)} betas given, {p} shapedirs has {sd.shape[2]} components")
        v = v + sd[:, :, :len(betas)].astype(np.float64) @ betas
    faces = arrays["f"].astype(np.int64)
    if faces.min() < 0 or faces.max() >= n:
        raise SmplhError(f"smplh: {p} `f` holds vertex indices outside [0, {n})")
    joints = arrays["J_regressor"].astype(np.float64) @ v  # (52, 3)
    w = arrays["weights"].astype(np.float64)
    if (w < 0).any():
        raise SmplhError(f"smplh: {p} `weights` has negative entries")
    order = np.argsort(-w, axis=1, kind="stable")[:, :INFLUENCES]  # (N, 4) largest first
    top = np.take_along_axis(w, order, 1)
    s = top.sum(1, keepdims=True)
    if (s <= 0).any():
        raise SmplhError(f"smplh: {p} has a vertex without positive skin weight")
    body = BodyAsset(list(JOINT_NAMES), list(PARENTS), joints.astype(np.float32), v.astype(np.float32),
                     _normals(v, faces).astype(np.float32), faces.astype(np.uint32), order.astype(np.uint16),
                     (top / s).astype(np.float32), header={"name": f"SMPL-H ({p.name}, user file)"})
    validate(body)
    return body
