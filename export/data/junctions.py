"""Continuity of consecutive clips of one take (dataset 2): measure the gap, decide whether to join.

Measured on the raw source motion at 30 fps (centimetres, the source's own scale), between the last
frame of clip n and the first frame of clip n + 1 of the same content and style:
- root gap: distance between the two Hips positions;
- pose gap: mean over the 21 source joints of the distance between their Hips-relative positions.
The same two numbers between the last two frames of a clip give the ordinary frame-to-frame step, the
scale a seamless junction should match. A junction is joined when both gaps are at most the thresholds
(JOIN_ROOT_CM, JOIN_POSE_CM); reports/corpus.md tabulates the distribution they were read from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bvh import Bvh, forward_kinematics, local_transforms

JOIN_ROOT_CM = 3.0
JOIN_POSE_CM = 3.0


@dataclass(frozen=True)
class Gap:
    root_cm: float
    pose_cm: float

    def joinable(self) -> bool:
        return self.root_cm <= JOIN_ROOT_CM and self.pose_cm <= JOIN_POSE_CM


def _gap(a: np.ndarray, b: np.ndarray, hips: int) -> Gap:
    root = float(np.linalg.norm(b[hips] - a[hips]))
    pose = float(np.linalg.norm((b - b[hips]) - (a - a[hips]), axis=-1).mean())
    return Gap(root, pose)


def junction_gap(first: Bvh, second: Bvh) -> Gap:
    """Gap between the last frame of `first` and the first frame of `second`."""
    pa = forward_kinematics(first.parents, *local_transforms(_frames(first, [-1])))[0][0]
    pb = forward_kinematics(second.parents, *local_transforms(_frames(second, [0])))[0][0]
    return _gap(pa, pb, first.index("Hips"))


def frame_step(clip: Bvh) -> Gap:
    """The same measures between the last two frames of a clip (the ordinary step)."""
    if clip.num_frames < 2:
        return Gap(0.0, 0.0)
    p = forward_kinematics(clip.parents, *local_transforms(_frames(clip, [-2, -1])))[0]
    return _gap(p[0], p[1], clip.index("Hips"))


def _frames(bvh: Bvh, frames: list[int]) -> Bvh:
    return Bvh(bvh.names, bvh.parents, bvh.offsets, bvh.channels, bvh.frame_time,
               bvh.motion[frames].astype(np.float64), bvh.end_sites, bvh.source)
