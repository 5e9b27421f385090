"""SMPL-H skeleton: 52 joint names (DESIGN §2 order), parents and the left/right mirror permutation."""

from __future__ import annotations

NUM_JOINTS = 52

_BODY_NAMES = [
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck",
    "left_collar", "right_collar", "head", "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist", "right_wrist",
]
_FINGERS = ["index", "middle", "pinky", "ring", "thumb"]


def _hand_names(side: str) -> list[str]:
    return [f"{side}_{finger}{k}" for finger in _FINGERS for k in (1, 2, 3)]


JOINT_NAMES: list[str] = _BODY_NAMES + _hand_names("left") + _hand_names("right")

PARENTS: list[int] = [
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19,
    20, 22, 23, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35,
    21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50,
]

JOINT_INDEX: dict[str, int] = {name: i for i, name in enumerate(JOINT_NAMES)}


def _mirror_name(name: str) -> str:
    if name.startswith("left_"):
        return "right_" + name[len("left_"):]
    if name.startswith("right_"):
        return "left_" + name[len("right_"):]
    return name


# MIRROR[j] = index of the joint that j becomes under a left/right reflection.
MIRROR: list[int] = [JOINT_INDEX[_mirror_name(n)] for n in JOINT_NAMES]


def children(parents: list[int] | None = None) -> list[list[int]]:
    """Children lists for each joint of a parent array (default: SMPL-H)."""
    par = PARENTS if parents is None else parents
    out: list[list[int]] = [[] for _ in par]
    for j, p in enumerate(par):
        if p >= 0:
            out[p].append(j)
    return out


def _check() -> None:
    if len(JOINT_NAMES) != NUM_JOINTS or len(PARENTS) != NUM_JOINTS:
        raise AssertionError("skeleton: expected 52 joint names and parents")
    for j, p in enumerate(PARENTS):
        if j > 0 and not 0 <= p < j:
            raise AssertionError(f"skeleton: parent of joint {j} is {p}, must precede it")
    for j, m in enumerate(MIRROR):
        if MIRROR[m] != j or PARENTS[m] != (-1 if PARENTS[j] < 0 else MIRROR[PARENTS[j]]):
            raise AssertionError(f"skeleton: mirror of joint {j} is inconsistent")


_check()
