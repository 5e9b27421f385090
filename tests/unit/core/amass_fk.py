"""Independent reader of an AMASS SMPL-H npz (numpy only): forward kinematics of its poses on a
rest skeleton, with AMASS's conventions (axis-angle Rodrigues, pelvis = J_0 + trans).

    python3 amass_fk.py motion.npz rest.json out.json

rest.json: {"rest": [[x, y, z]] * 52, "parents": [52]}. Writes {"keys", "shapes", "gender",
"mocap_framerate", "joints": (T, 52, 3), "root_tilt_deg": (T,), "local_angle_deg": (T, 52)}.
"""

import json
import sys

import numpy as np


def rodrigues(aa: np.ndarray) -> np.ndarray:
    """(..., 3) axis-angle -> (..., 3, 3)."""
    theta = np.linalg.norm(aa, axis=-1, keepdims=True)
    k = aa / np.maximum(theta, 1e-12)
    kx, ky, kz = k[..., 0], k[..., 1], k[..., 2]
    zero = np.zeros_like(kx)
    K = np.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], axis=-1).reshape(aa.shape[:-1] + (3, 3))
    s, c = np.sin(theta)[..., None], np.cos(theta)[..., None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def main() -> None:
    npz_path, rest_path, out_path = sys.argv[1:4]
    data = np.load(npz_path)
    rest_doc = json.load(open(rest_path))
    rest = np.asarray(rest_doc["rest"], dtype=np.float64)  # (52, 3)
    parents = rest_doc["parents"]
    poses = data["poses"]  # (T, 156)
    trans = data["trans"]  # (T, 3)
    T = poses.shape[0]
    R = rodrigues(poses.reshape(T, 52, 3))  # (T, 52, 3, 3)
    G = np.zeros_like(R)
    pos = np.zeros((T, 52, 3))
    G[:, 0] = R[:, 0]
    pos[:, 0] = rest[0] + trans
    for j in range(1, 52):
        p = parents[j]
        G[:, j] = G[:, p] @ R[:, j]
        pos[:, j] = pos[:, p] + np.einsum("tab,b->ta", G[:, p], rest[j] - rest[p])
    up = G[:, 0] @ np.array([0.0, 1.0, 0.0])  # the body's up axis in the Z-up world
    tilt = np.degrees(np.arccos(np.clip(up[:, 2], -1, 1)))
    angle = np.degrees(np.arccos(np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)))
    json.dump({
        "keys": sorted(data.files),
        "shapes": {k: list(data[k].shape) for k in data.files},
        "dtypes": {k: str(data[k].dtype) for k in data.files},
        "gender": str(data["gender"]),
        "mocap_framerate": float(data["mocap_framerate"]),
        "betas": data["betas"].tolist(),
        "dmpls_max_abs": float(np.abs(data["dmpls"]).max()) if data["dmpls"].size else 0.0,
        "joints": pos.tolist(),
        "root_tilt_deg": tilt.tolist(),
        "local_angle_deg": angle.tolist(),
    }, open(out_path, "w"))


if __name__ == "__main__":
    main()
