"""A small matplotlib renderer for meshes and skeletons (orthographic, flat Lambert shading).

Painter's algorithm over triangles: fast enough for ~30k triangles, no OpenGL needed.
Views are named by where the camera sits, in the coordinates given (body frame: Y up, faces +Z):
    "front" camera on +Z looking at the face, "back" on -Z, "left" on +X (the body's left),
    "right" on -X, "top" on +Y. For world (Z-up) data pass up="z".
render_report draws the body report of `python -m export body --report DIR` (rest T-pose, a posed frame
through FK + LBS, the left hand).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402

from ..geometry import kinematics, rotations as R  # noqa: E402
from ..geometry.skeleton import JOINT_INDEX, NUM_JOINTS, PARENTS  # noqa: E402
from .asset import BodyAsset  # noqa: E402

# camera (right, up, toward-camera) axes in body frame coordinates
_VIEWS = {
    "front": ([1, 0, 0], [0, 1, 0], [0, 0, 1]),
    "back": ([-1, 0, 0], [0, 1, 0], [0, 0, -1]),
    "left": ([0, 0, -1], [0, 1, 0], [1, 0, 0]),
    "right": ([0, 0, 1], [0, 1, 0], [-1, 0, 0]),
    "top": ([1, 0, 0], [0, 0, -1], [0, 1, 0]),
}
# world (Z up) data: map to body-like coordinates first, (x, y, z) -> (x, z, -y), faces -Y in world
_Z_UP = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], dtype=np.float64)


def view_basis(view: str, up: str = "y") -> np.ndarray:
    """(3, 3) rows right, up, toward-camera for a named view."""
    if view not in _VIEWS:
        raise ValueError(f"render.view_basis: unknown view {view!r}; expected one of {sorted(_VIEWS)}")
    if up not in ("y", "z"):
        raise ValueError(f"render.view_basis: up must be 'y' or 'z', got {up!r}")
    basis = np.asarray(_VIEWS[view], dtype=np.float64)
    return basis @ _Z_UP if up == "z" else basis


def draw_mesh(ax, verts: np.ndarray, faces: np.ndarray, view: str = "front", up: str = "y",
              color: Sequence[float] = (0.75, 0.62, 0.52), light: Sequence[float] = (0.3, 0.5, 1.0),
              backface: Sequence[float] = (0.9, 0.1, 0.6)) -> np.ndarray:
    """Draw a triangle mesh; back-facing triangles (inverted normals) are drawn in `backface` colour.

    Returns the (N, 2) projected vertices.
    """
    verts = np.asarray(verts, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    if verts.ndim != 2 or verts.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"render.draw_mesh: need verts (N, 3) and faces (F, 3), got {verts.shape}, {faces.shape}")
    cam = verts @ view_basis(view, up).T  # (N, 3): screen x, screen y, depth toward camera
    tri = cam[faces]  # (F, 3, 3)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-15)
    facing = n[:, 2] > 0
    l = np.asarray(light, dtype=np.float64)
    shade = 0.25 + 0.75 * np.clip(np.abs(n @ (l / np.linalg.norm(l))), 0, 1)
    base = np.where(facing[:, None], np.asarray(color)[None], np.asarray(backface)[None])
    rgb = np.clip(base * shade[:, None], 0, 1)
    order = np.argsort(tri[:, :, 2].mean(1))  # far to near
    coll = PolyCollection(tri[order][:, :, :2], facecolors=rgb[order], edgecolors="none", antialiased=False)
    ax.add_collection(coll)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return cam[:, :2]


def draw_skeleton(ax, joints: np.ndarray, parents: Sequence[int], view: str = "front", up: str = "y",
                  color: str = "tab:blue", labels: bool = False) -> None:
    """Draw bones as lines and joints as dots, on top of whatever is in ax."""
    joints = np.asarray(joints, dtype=np.float64)
    cam = joints @ view_basis(view, up).T
    segs = [(cam[p, :2], cam[j, :2]) for j, p in enumerate(parents) if p >= 0]
    ax.add_collection(LineCollection(segs, colors=color, linewidths=1.2, zorder=5))
    ax.scatter(cam[:, 0], cam[:, 1], s=6, c=color, zorder=6)
    if labels:
        for j, (x, y) in enumerate(cam[:, :2]):
            ax.annotate(str(j), (x, y), fontsize=5, zorder=7)
    ax.set_aspect("equal")
    ax.autoscale_view()


def render_views(path: str | Path, verts: np.ndarray, faces: np.ndarray, views: Sequence[str] = ("front", "left"),
                 joints: np.ndarray | None = None, parents: Sequence[int] | None = None, up: str = "y",
                 title: str = "", grid: bool = True, size: float = 5.0, dpi: int = 130,
                 box: tuple[Sequence[float], Sequence[float]] | None = None) -> Path:
    """Render several views side by side into a PNG; optional skeleton overlay. Returns the path.

    box = (lo, hi) keeps only triangles whose vertices all lie in that axis-aligned box (a close-up).
    """
    faces = np.asarray(faces)
    if box is not None:
        inside = np.all((verts >= np.asarray(box[0])) & (verts <= np.asarray(box[1])), axis=1)
        faces = faces[inside[faces].all(1)]
        if len(faces) == 0:
            raise ValueError(f"render.render_views: no triangle inside box {box}")
    fig, axes = plt.subplots(1, len(views), figsize=(size * len(views), size * 1.2), squeeze=False)
    for ax, view in zip(axes[0], views):
        cam = draw_mesh(ax, verts, faces, view, up)
        if joints is not None and parents is not None:
            draw_skeleton(ax, joints, parents, view, up)
        if box is not None:
            used = cam[np.unique(faces)]
            pad = 0.02 * float(np.ptp(used, axis=0).max())
            ax.set_xlim(used[:, 0].min() - pad, used[:, 0].max() + pad)
            ax.set_ylim(used[:, 1].min() - pad, used[:, 1].max() + pad)
        ax.set_title(view, fontsize=9)
        ax.grid(grid, lw=0.3)
        ax.tick_params(labelsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def demo_pose() -> np.ndarray:
    """(52, 3, 3) local rotations for the report: arms raised, left forearm twisted and bent,
    right hip and left knee flexed, fingers curled on the right hand."""
    rots = np.tile(np.eye(3), (NUM_JOINTS, 1, 1))
    j = JOINT_INDEX
    rots[j["left_shoulder"]] = R.rot_z(np.array(1.0))
    rots[j["right_shoulder"]] = R.rot_z(np.array(-1.3))
    rots[j["left_elbow"]] = R.rot_y(np.array(-1.2)) @ R.rot_x(np.array(1.4))
    rots[j["left_knee"]] = R.rot_x(np.array(1.6))
    rots[j["right_hip"]] = R.rot_x(np.array(-1.0))
    rots[j["spine2"]] = R.rot_y(np.array(0.3))
    for f in ("index", "middle", "pinky", "ring"):
        for k in (1, 2, 3):
            rots[j[f"right_{f}{k}"]] = R.rot_z(np.array(-0.8))
    return rots


def render_report(body: BodyAsset, out_dir: Path) -> list[Path]:
    """T-pose (front, left, top) and a posed frame (front, left) PNGs, skeleton overlaid."""
    t = lambda a: torch.from_numpy(np.asarray(a, dtype=np.float64))  # noqa: E731
    g, p = kinematics.forward_kinematics(t(body.rest_joints), PARENTS, t(demo_pose()), torch.zeros(3, dtype=torch.float64))
    v = kinematics.lbs(kinematics.skinning_transforms(g, p, t(body.rest_joints)), t(body.positions),
                       torch.from_numpy(body.skin_indices.astype(np.int64)), t(body.skin_weights))
    out = [render_views(out_dir / "tpose.png", body.positions, body.faces, ("front", "left", "top"),
                        body.rest_joints, PARENTS, title=f"{body.name}: rest T-pose, body frame (m)"),
           render_views(out_dir / "posed.png", v.numpy(), body.faces, ("front", "left"), p.numpy(), PARENTS,
                        title="FK + LBS: arms raised, left forearm twisted 80 deg and bent, knee/hip flexed"),
           render_views(out_dir / "hand.png", body.positions, body.faces, ("front", "top"),
                        body.rest_joints, PARENTS, box=((0.4, 0.3, -0.2), (0.9, 0.6, 0.2)),
                        title="rest T-pose, left hand: fingers along +x, palm down, thumb forward")]
    return out
