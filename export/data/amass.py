"""Read an AMASS SMPL-H motion npz and turn it into corpus frames at 20 fps.

An AMASS SMPL-H file (the user's, never shipped) holds `poses` (T, 156) axis-angle (global 3, body
21 x 3, left hand 15 x 3, right hand 15 x 3: DESIGN §2), `trans` (T, 3) (the SMPL-H translation: the
root rotates about the rest pelvis joint, then trans is added), `mocap_framerate` (a scalar; some
files spell it `mocap_frame_rate`), `betas` (16 or 10) and `gender`. AMASS is Z up, metres, as our
world, and its joint rotations are relative to the SMPL-H T-pose rest, so a frame is a direct change
of rotation form (axis-angle -> 6D rows); no retargeting. Frame rates (60, 100, 120, 150, 250 ...)
are resampled to exactly 20 fps with export/data/resample.py (slerp / linear), not by a whole-frame
stride (the official loader strides by int(fps / 20), which gives 21.4 fps for 150 fps files).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ..geometry import frame as frame_mod
from . import resample

FPS = 20
POSE_DIM = 156  # 52 joints x 3


class AmassError(ValueError):
    """An AMASS file that cannot be used (missing, unreadable, wrong keys or shapes)."""


class MissingAmassFile(AmassError):
    """The AMASS file a BABEL row points at (feat_p) is not under the AMASS root."""


@dataclass(frozen=True)
class AmassMotion:
    poses: np.ndarray   # (T, 156) float64 axis-angle
    trans: np.ndarray   # (T, 3) float64
    fps: float
    betas: np.ndarray   # (B,) float64 (empty when the file has none)
    gender: str
    path: str

    @property
    def frames(self) -> int:
        return self.poses.shape[0]


def _scalar(data, key: str, where: str) -> float:
    try:
        v = float(np.asarray(data[key]).reshape(-1)[0])
    except (ValueError, IndexError, TypeError) as e:
        raise AmassError(f"amass: {where} `{key}` is not a number: {e}") from e
    return v


def read_amass(path: str | Path) -> AmassMotion:
    """Read and check one AMASS SMPL-H npz; AmassError / MissingAmassFile name the file and the fault."""
    p = Path(path)
    if not p.is_file():
        raise MissingAmassFile(f"amass: AMASS file {p} not found")
    try:
        data = np.load(p, allow_pickle=False)
        keys = set(data.files)
    except Exception as e:  # noqa: BLE001 - any read failure is a bad file
        raise AmassError(f"amass: cannot read {p} as npz: {e}") from e
    for key in ("poses", "trans"):
        if key not in keys:
            raise AmassError(f"amass: {p} has no `{key}` (keys: {sorted(keys)})")
    rate_key = "mocap_framerate" if "mocap_framerate" in keys else "mocap_frame_rate"
    if rate_key not in keys:
        raise AmassError(f"amass: {p} has no `mocap_framerate` (keys: {sorted(keys)})")
    poses = np.asarray(data["poses"], dtype=np.float64)
    trans = np.asarray(data["trans"], dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != POSE_DIM:
        raise AmassError(f"amass: {p} `poses` has shape {poses.shape}, expected (T, {POSE_DIM}) (SMPL-H)")
    if trans.shape != (poses.shape[0], 3):
        raise AmassError(f"amass: {p} `trans` has shape {trans.shape}, expected ({poses.shape[0]}, 3)")
    if not (np.isfinite(poses).all() and np.isfinite(trans).all()):
        raise AmassError(f"amass: {p} `poses` or `trans` holds non-finite values")
    fps = _scalar(data, rate_key, str(p))
    if not (np.isfinite(fps) and fps > 0):
        raise AmassError(f"amass: {p} `{rate_key}` = {fps} must be a positive frame rate")
    betas = np.asarray(data["betas"], dtype=np.float64).reshape(-1) if "betas" in keys else np.zeros(0)
    gender = str(np.asarray(data["gender"]).reshape(-1)[0]) if "gender" in keys else ""
    if gender.startswith("b'") and gender.endswith("'"):  # bytes stored as a numpy string
        gender = gender[2:-1]
    return AmassMotion(poses, trans, fps, betas, gender, str(p))


def to_frames(motion: AmassMotion, fps: float = FPS) -> np.ndarray:
    """(F, 315) float32 frames at `fps` (docs/contracts.md): rotations slerped, translation linear."""
    t = motion.frames
    aa = motion.poses.reshape(t, POSE_DIM // 3, 3)  # (T, 156) -> (T, 52, 3)
    mats, trans = resample.resample_axis_angle(aa, motion.trans, motion.fps, fps)  # (F, 52, 3, 3), (F, 3)
    frames = frame_mod.pack(torch.from_numpy(np.asarray(mats)), torch.from_numpy(trans))  # (F, 315)
    return frames.numpy().astype(np.float32)
