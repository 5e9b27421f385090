"""A left/right symmetric rest skeleton for the data tests' bodies (test_retarget, test_corpus_data)."""

import numpy as np

from export.geometry.skeleton import JOINT_INDEX

FINGERS = ("index", "middle", "pinky", "ring", "thumb")


def symmetric_rest(points: dict[str, tuple[float, float, float]], finger_x: float) -> np.ndarray:
    """(52, 3) rest joints: `points` for the centre and left joints, mirrored (x -> -x) to the right
    ones; the fingers of each hand in a row from |x| = finger_x (+3 cm a segment), palm height 0.45 m."""
    rest = np.zeros((52, 3))
    for name, v in points.items():
        rest[JOINT_INDEX[name]] = v
        if name.startswith("left_"):
            rest[JOINT_INDEX["right_" + name[5:]]] = (-v[0], v[1], v[2])
    for side, s in (("left", 1), ("right", -1)):
        for i, f in enumerate(FINGERS):
            for k in (1, 2, 3):
                rest[JOINT_INDEX[f"{side}_{f}{k}"]] = (s * (finger_x + 0.03 * k), 0.45, 0.03 - 0.015 * i)
    return rest
