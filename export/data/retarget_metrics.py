"""How good a retargeted motion is: joint position error against the source skeleton scaled to our
body's proportions bone by bone (and scaled uniformly), foot sliding compared with the source's,
ground penetration and floating (docs/corpus_format.md, reports/corpus.md).
"""

from __future__ import annotations

import numpy as np

from ..geometry.skeleton import JOINT_INDEX
from .retarget import (CONTACT_SPEED, FOOT_JOINTS, LIMB_BONES, POSITION_MAP, SIDES, SOURCE_JOINTS, SOURCE_OF,
                       Retargeted, foot_speed, frame_from, sole_heights)

CONTACT_HEIGHT = 0.05  # m above the clip's ground estimate
SLIDE_HEIGHT = 0.03  # m: a foot joint within this of its lowest level in the clip (5th percentile) is low
SLIDE_SPEED = 0.5  # m/s: ... and slower than this is planted; sliding = its mean speed while planted
SOURCE_FEET = ("Foot_L", "Foot_R", "Toes_L", "Toes_R")

# the source scaled to our body's proportions, bone by bone: body joint -> (anchor body joint, source
# joint, source anchor); "hips" is the midpoint of the two hip joints (where retarget() puts the root).
# Each target joint = its anchor's target + our rest length (anchor -> joint) x the source direction
# (source anchor -> source joint). Topological order. The collars hang off the chest beside the neck:
# there the source's direction (Chest -> Shoulder, 21 deg off the spine against our 5 deg) is where its
# rig puts the joint, not motion, so their target is our rest offset carried by the source's chest frame
# (up = Chest -> Neck, across = the shoulder line), marked "chest_frame".
PROPORTION_CHAIN = [
    *((f"{side}_hip", "hips", SOURCE_OF[f"{side}_hip"], "hips") for side, _ in SIDES),
    ("spine1", "hips", "Spine", "hips"), ("spine2", "spine1", "Chest", "Spine"),
    ("neck", "spine2", "Neck", "Chest"), ("head", "neck", "Head", "Neck"),
    *((f"{side}_collar", "spine2", "chest_frame", "Chest") for side, _ in SIDES),
    *((f"{side}_{child}", f"{side}_{joint}", SOURCE_OF[f"{side}_{child}"], SOURCE_OF[f"{side}_{joint}"])
      for joint, child in LIMB_BONES for side, _ in SIDES),
]


def planted_slide(positions: np.ndarray, idx: list[int], fps: float) -> float:
    """Mean horizontal speed (m/s) of foot joints idx over their planted frames (low and slow); the same
    definition on our body and on the source tells whether retargeting adds sliding."""
    z = positions[:, idx, 2]  # (F, K)
    low = z - np.percentile(z, 5, axis=0) < SLIDE_HEIGHT
    v = foot_speed(positions, fps, idx)
    planted = low & (v < SLIDE_SPEED)
    return float(v[planted].mean()) if planted.any() else 0.0


def proportioned_source(source: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """The source skeleton scaled to our body's proportions bone by bone (PROPORTION_CHAIN):
    source (F, 21, 3) world joints -> (F, 20, 3) targets for the body joints of POSITION_MAP, in its order.
    Bone directions are the source's, bone lengths ours; the hips midpoint is the source's."""
    def src_p(name: str) -> np.ndarray:  # (F, 3)
        if name == "hips":
            return 0.5 * (source[:, SOURCE_JOINTS.index("UpperLeg_L")] + source[:, SOURCE_JOINTS.index("UpperLeg_R")])
        return source[:, SOURCE_JOINTS.index(name)]

    def rest_p(name: str) -> np.ndarray:  # (3,)
        if name == "hips":
            return 0.5 * (rest[JOINT_INDEX["left_hip"]] + rest[JOINT_INDEX["right_hip"]])
        return rest[JOINT_INDEX[name]]

    target = {"hips": src_p("hips")}
    chest_src = frame_from(src_p("Neck") - src_p("Chest"), src_p("Shoulder_L") - src_p("Shoulder_R"))  # (F, 3, 3)
    chest_rest = frame_from(rest_p("neck") - rest_p("spine2"), rest_p("left_collar") - rest_p("right_collar"))
    for body_j, anchor, src_j, src_anchor in PROPORTION_CHAIN:
        if src_j == "chest_frame":
            offset = chest_rest.T @ (rest_p(body_j) - rest_p(anchor))  # (3,) in the chest frame
            target[body_j] = target[anchor] + np.einsum("fab,b->fa", chest_src, offset)
            continue
        length = float(np.linalg.norm(rest_p(body_j) - rest_p(anchor)))
        d = src_p(src_j) - src_p(src_anchor)  # (F, 3)
        d = d / np.maximum(np.linalg.norm(d, axis=-1, keepdims=True), 1e-9)
        target[body_j] = target[anchor] + length * d
    return np.stack([target[b] for b in POSITION_MAP], axis=1)  # (F, 20, 3)


def retarget_metrics(res: Retargeted, rest: np.ndarray, sole_y: float, fps: float) -> dict:
    """Joint position error vs the source scaled to our proportions bone by bone (mpjpe_cm, max_err_cm,
    worst_joint) and vs the source scaled uniformly by leg length (mpjpe_uniform_cm: adds the two
    skeletons' proportion differences), foot sliding, ground penetration and floating."""
    body_idx = [JOINT_INDEX[b] for b in POSITION_MAP]
    src_idx = [SOURCE_JOINTS.index(s) for s in POSITION_MAP.values()]
    err_uniform = np.linalg.norm(res.positions[:, body_idx] - res.source[:, src_idx], axis=-1)  # (F, 20)
    err = np.linalg.norm(res.positions[:, body_idx] - proportioned_source(res.source, rest), axis=-1)  # (F, 20)
    soles = sole_heights(res.positions, rest, sole_y)  # (F, 4)
    speed = foot_speed(res.positions, fps)
    low = soles.min(1)
    contact = (soles < CONTACT_HEIGHT) & (speed < CONTACT_SPEED)
    per_joint = err.mean(0)
    return {
        "mpjpe_cm": float(err.mean() * 100),
        "max_err_cm": float(err.max() * 100),
        "worst_joint": list(POSITION_MAP)[int(per_joint.argmax())],
        "mpjpe_uniform_cm": float(err_uniform.mean() * 100),
        "max_err_uniform_cm": float(err_uniform.max() * 100),
        "slide_cm_s": planted_slide(res.positions, [JOINT_INDEX[n] for n in FOOT_JOINTS], fps) * 100,
        "slide_source_cm_s": planted_slide(res.source, [SOURCE_JOINTS.index(n) for n in SOURCE_FEET], fps) * 100,
        "penetration_cm": float(max(0.0, -low.min()) * 100),
        "penetration_frac": float((low < -0.01).mean()),
        "float_cm": float(np.median(low[contact.any(1)]) * 100) if contact.any() else float("nan"),
        "airborne_frac": float((low > CONTACT_HEIGHT).mean()),
    }
