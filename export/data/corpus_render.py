"""Look at the retargeting: source skeleton beside our skinned body, a few frames per clip (PNG).

    python -m export corpus-render CLIP_NAME [CLIP_NAME ...] [--out reports/retarget]

Each PNG: one row of frames, front-ish 3D view (world Z up); the scaled source skeleton (red) is drawn
0.9 m to the body's right of our body (grey mesh points + blue skeleton); the last panel is a top view of
the pelvis path with the facing direction (body +Z mapped by the global orientation) every 10 frames.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ..geometry.skeleton import PARENTS

SOURCE_BONES = [("Hips", "Spine"), ("Spine", "Chest"), ("Chest", "Neck"), ("Neck", "Head"),
                ("Chest", "Shoulder_L"), ("Shoulder_L", "UpperArm_L"), ("UpperArm_L", "LowerArm_L"),
                ("LowerArm_L", "Hand_L"), ("Chest", "Shoulder_R"), ("Shoulder_R", "UpperArm_R"),
                ("UpperArm_R", "LowerArm_R"), ("LowerArm_R", "Hand_R"), ("Hips", "UpperLeg_L"),
                ("UpperLeg_L", "LowerLeg_L"), ("LowerLeg_L", "Foot_L"), ("Foot_L", "Toes_L"),
                ("Hips", "UpperLeg_R"), ("UpperLeg_R", "LowerLeg_R"), ("LowerLeg_R", "Foot_R"),
                ("Foot_R", "Toes_R")]


def render_clip(title: str, frames: np.ndarray, source: np.ndarray, body, out: Path, picks: list[int]) -> Path:
    """frames (F, 315) of our body, source (F, 21, 3) scaled source joints in the same world."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..geometry import frame as frame_mod
    from ..geometry.kinematics import skin_frames
    from .retarget import SOURCE_JOINTS

    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    joints, verts = skin_frames(np.asarray(frames[picks], np.float64), body.rest_joints.astype(np.float64), PARENTS,
                                body.positions.astype(np.float64), body.skin_indices.astype(np.int64),
                                body.skin_weights.astype(np.float64))
    faces = body.faces.astype(np.int64)
    joints, verts = joints.numpy(), verts.numpy()
    g = frame_mod.global_rotation(np.asarray(frames, np.float64)).numpy()  # (F, 3, 3)
    n = len(picks)
    fig = plt.figure(figsize=(4.2 * (n + 1), 5.0))
    for k, f in enumerate(picks):
        ax = fig.add_subplot(1, n + 1, k + 1, projection="3d")
        right = g[f] @ np.array([-1.0, 0.0, 0.0])  # the body's right side (body -x)
        right[2] = 0
        right = right / max(np.linalg.norm(right), 1e-9) * 0.9
        c = joints[k, 0]
        v = verts[k]
        tri = v[faces]  # (F, 3 corners, 3)
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        nrm /= np.maximum(np.linalg.norm(nrm, axis=-1, keepdims=True), 1e-12)
        shade = 0.35 + 0.6 * np.clip(nrm @ np.array([0.3, -0.5, 0.8]), 0, 1)
        ax.add_collection3d(Poly3DCollection(tri, facecolors=np.repeat(shade[:, None], 3, 1), linewidths=0,
                                             alpha=0.35))
        for j, p in enumerate(PARENTS):
            if p >= 0 and j < 22:
                ax.plot(*zip(joints[k, p], joints[k, j]), c="tab:blue", lw=2)
        s = source[f] + right
        for a, b in SOURCE_BONES:
            ia, ib = SOURCE_JOINTS.index(a), SOURCE_JOINTS.index(b)
            ax.plot(*zip(s[ia], s[ib]), c="tab:red", lw=1.5)
        mid = c + right / 2
        ax.set_xlim(mid[0] - 1.0, mid[0] + 1.0)
        ax.set_ylim(mid[1] - 1.0, mid[1] + 1.0)
        ax.set_zlim(0, 2.0)
        ax.plot([mid[0] - 1, mid[0] + 1], [mid[1], mid[1]], [0, 0], c="k", lw=0.5)
        ax.plot([mid[0], mid[0]], [mid[1] - 1, mid[1] + 1], [0, 0], c="k", lw=0.5)
        fwd = g[f] @ np.array([0.0, 0.0, 1.0])
        az = np.degrees(np.arctan2(fwd[1], fwd[0]))
        ax.view_init(elev=10, azim=az + 35)  # look at the body from its front, a little to the side
        ax.set_title(f"frame {f}", fontsize=8)
        ax.set_box_aspect((1, 1, 1))
        ax.tick_params(labelsize=5)
    ax = fig.add_subplot(1, n + 1, n + 1)
    tr = frames[:, 312:315]
    lo, hi = tr[:, :2].min(0), tr[:, :2].max(0)
    c2, r2 = (lo + hi) / 2, max(0.6, float((hi - lo).max()) / 2 + 0.3)
    ax.plot(tr[:, 0], tr[:, 1], c="k", lw=1)
    for f in range(0, len(frames), 10):
        fwd = g[f] @ np.array([0.0, 0.0, 1.0])
        ax.arrow(tr[f, 0], tr[f, 1], 0.12 * r2 * fwd[0], 0.12 * r2 * fwd[1], head_width=0.03 * r2,
                 color="tab:blue")
    ax.set_xlim(c2[0] - r2, c2[0] + r2)
    ax.set_ylim(c2[1] - r2, c2[1] + r2)
    ax.set_aspect("equal")
    ax.plot(*tr[0, :2], "go")
    ax.set_xlabel("x (m)", fontsize=7)
    ax.set_ylabel("y (m)", fontsize=7)
    ax.set_title("top view: pelvis path (start green), facing", fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out


def main(argv: list[str] | None = None) -> int:
    from .archive import ARCHIVES, read_archive
    from ..body.asset import load_body
    from .corpus import DEFAULT_BODY, DEFAULT_DATA, FPS, calibrate, source_motion
    from ..geometry import frame as frame_mod
    from . import retarget as rt

    ap = argparse.ArgumentParser(prog="python -m export corpus-render", description=__doc__.splitlines()[0])
    ap.add_argument("clips", nargs="+")
    ap.add_argument("--out", type=Path, default=Path("reports/retarget"))
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--body", type=Path, default=DEFAULT_BODY)
    ap.add_argument("--frames", type=int, default=4)
    args = ap.parse_args(argv)
    body = load_body(args.body)
    rest = body.rest_joints.astype(np.float64)
    sole_y = float(body.positions[:, 1].min())
    wanted = set(args.clips)
    ds1, _ = read_archive(args.data / ARCHIVES[1], 1)
    cal, _ = calibrate(ds1)
    pool = {c.name: c for c in ds1}
    if any(n.startswith("dataset-2") for n in wanted):
        ds2, _ = read_archive(args.data / ARCHIVES[2], 2)
        pool.update({c.name: c for c in ds2 if c.name in wanted})
    for name in args.clips:
        if name not in pool:
            raise SystemExit(f"corpus_render: no clip named {name!r}")
        src, _ = source_motion([pool[name]])
        res = rt.retarget(src, rest, cal, sole_y, FPS)
        frames = frame_mod.pack(res.rotations, res.trans).numpy()
        f = frames.shape[0]
        picks = [int(round(x)) for x in np.linspace(0, f - 1, args.frames + 2)[1:-1]]
        out = render_clip(name, frames, res.source, body, args.out / f"{name}.png", picks)
        print(out)
    return 0
