"""Retarget the Bandai-Namco 22-joint skeleton onto our SMPL-H body (52 joints).

Method (world-space direction matching down the tree, no Euler copying):
- Source positions (Y up, cm) -> world Z up, metres: p_w = A p * 0.01 * scale, A = Rx(+90 deg),
  scale = our leg length / the source's (hip -> knee -> ankle).
- Every driven body joint j gets a world frame F(d, s) from a primary direction d (its bone: joint ->
  child) and a secondary direction s (the twist reference). The same construction on our rest joints
  gives F0; the world rotation is G_j = F(d_t, s_t) F0^T, so G_j maps our rest bone exactly onto the
  source bone direction.
  * pelvis: d = hip line (left - right), s = spine direction (hips -> spine).
  * spine1: d = Spine -> Chest, s = mean of the hip and shoulder lines.
  * spine2, spine3: d = Chest -> Neck (the source Chest drives both), s = shoulder line.
  * neck, collars, hips, knees, ankles, shoulders, elbows: d = their bone; s = a fixed axis of the
    source joint's own frame, a_j, calibrated once (`calibrate`) as the mean over many frames of
    Q_j^T r_j, where r_j is the anatomical reference the rest axis s0_j stands for: the knee bend normal
    (thigh x shin) for hips, knees and ankles, the elbow bend normal for shoulders and elbows, the shoulder
    line for the neck, the chest's up direction for the collars. So limbs take their twist from their
    bend planes wherever they bend, and keep a continuous twist when they are straight.
  * leaves without a source child (head, wrists, toes): the source's relative rotation expressed in our
    parent's frame: G_leaf = Q_leaf Q_parent^T G_parent.
  * fingers: one fixed relaxed pose (a small curl about each finger's bend axis).
- Translation: our hip centre lands on the scaled source hip centre; the motion (one clip, or one take of
  joined clips) is then lifted so the median, over frames where a foot joint is slower than
  CONTACT_SPEED, of the lowest sole height is 0 (feet on z = 0). The sole below a foot joint is
  estimated as the joint's height minus its rest height above the rest mesh's soles. Our rest pelvis
  is the origin, so the pelvis world position equals x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.skeleton import JOINT_INDEX, JOINT_NAMES, NUM_JOINTS, PARENTS

A_YUP_TO_ZUP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # Rx(+90 deg)

SOURCE_JOINTS = [
    "Hips", "Spine", "Chest", "Neck", "Head", "Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L",
    "Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L",
    "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R",
]

SIDES = (("left", "L"), ("right", "R"))  # our joints are named "left_knee", the source's "LowerLeg_L"
# our limb joints (without the side) -> the source joint at the same place
LIMB_SOURCE = {"hip": "UpperLeg", "knee": "LowerLeg", "ankle": "Foot", "foot": "Toes", "collar": "Shoulder",
               "shoulder": "UpperArm", "elbow": "LowerArm", "wrist": "Hand"}
# the limb bones (joint, child) of each side, from the body outwards
LIMB_BONES = (("collar", "shoulder"), ("shoulder", "elbow"), ("elbow", "wrist"), ("hip", "knee"), ("knee", "ankle"),
              ("ankle", "foot"))

# body joint -> source joint whose position it should match (used for the error measure), in our joint
# order; spine3 has no source joint
SOURCE_OF = {"spine1": "Spine", "spine2": "Chest", "neck": "Neck", "head": "Head",
             **{f"{side}_{part}": f"{src}_{s}" for part, src in LIMB_SOURCE.items() for side, s in SIDES}}
POSITION_MAP = {name: SOURCE_OF[name] for name in JOINT_NAMES[:22] if name in SOURCE_OF}

# body joint -> (body child whose direction is the primary axis, source (from, to) of that bone)
PRIMARY = {
    "spine1": ("spine2", ("Spine", "Chest")),
    "spine2": ("spine3", ("Chest", "Neck")),
    "spine3": ("neck", ("Chest", "Neck")),
    "neck": ("head", ("Neck", "Head")),
    **{f"{side}_{joint}": (f"{side}_{child}", (SOURCE_OF[f"{side}_{joint}"], SOURCE_OF[f"{side}_{child}"]))
       for joint, child in LIMB_BONES for side, _ in SIDES},
}

# limb joints with a calibrated twist axis: body joint -> (source joint, source child, reference kind);
# the reference of a leg joint is its knee's bend, of an arm joint its elbow's, of a collar the chest
TWIST_REFERENCE = {"collar": "chest_up", "hip": "knee", "knee": "knee", "ankle": "knee", "shoulder": "elbow",
                   "elbow": "elbow"}
CALIBRATED = {
    "neck": ("Neck", "Head", "shoulder_line"),
    **{f"{side}_{joint}": (*PRIMARY[f"{side}_{joint}"][1], ref if ref == "chest_up" else f"{ref}_{s}")
       for joint, ref in TWIST_REFERENCE.items() for side, s in SIDES},
}
# the rest-frame axis (our body frame: Y up, +Z forward, left = +x) each reference stands for:
# knee bend normal thigh x shin of a leg bending backwards = +x; elbow bend normal of a T-pose arm
# flexing forwards = -y (left, upper arm +x) / +y (right); shoulder line = +x; chest up = +y.
REST_REFERENCE = {
    "shoulder_line": (1.0, 0.0, 0.0), "chest_up": (0.0, 1.0, 0.0),
    "knee_L": (1.0, 0.0, 0.0), "knee_R": (1.0, 0.0, 0.0),
    "elbow_L": (0.0, -1.0, 0.0), "elbow_R": (0.0, 1.0, 0.0),
}
# joints without a source child: body joint -> (source joint, source parent, body parent)
LEAVES = {leaf: (SOURCE_OF[leaf], SOURCE_OF[parent], parent) for leaf, parent in (
    ("head", "neck"),
    *((f"{side}_{leaf}", f"{side}_{parent}") for parent, leaf in (("elbow", "wrist"), ("ankle", "foot")) for side, _ in SIDES))}
BEND_MIN_DEG = 25.0  # frames whose knee / elbow bends more than this calibrate the limb twist axes
FINGER_CURL_DEG = (12.0, 18.0, 12.0)  # relaxed hand: curl of segments 1, 2, 3 (thumb: half)


class RetargetError(ValueError):
    pass


def _normalize(v: np.ndarray, what: str) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    if np.any(n < 1e-9):
        raise RetargetError(f"retarget: degenerate direction for {what} (zero length)")
    return v / n


def frame_from(d: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Orthonormal frames (..., 3, 3), columns [x, y, z]: y = d, x = s made orthogonal to d."""
    y = d / np.linalg.norm(d, axis=-1, keepdims=True)
    x = s - np.sum(s * y, axis=-1, keepdims=True) * y
    x = x / np.maximum(np.linalg.norm(x, axis=-1, keepdims=True), 1e-12)
    z = np.cross(x, y)
    return np.stack([x, y, z], axis=-1)  # (..., 3 rows, 3 columns)


@dataclass
class SourceMotion:
    """Source joints at one frame rate: positions (F, 21, 3) cm Y up and rotations (F, 21, 3, 3)."""

    positions: np.ndarray
    rotations: np.ndarray

    def p(self, name: str) -> np.ndarray:
        return self.positions[:, SOURCE_JOINTS.index(name)]

    def q(self, name: str) -> np.ndarray:
        return self.rotations[:, SOURCE_JOINTS.index(name)]


def source_from_fk(names: list[str], glob_p: np.ndarray, glob_r: np.ndarray) -> SourceMotion:
    """Pick the 21 source joints (all but joint_Root) out of BVH FK results."""
    missing = [n for n in SOURCE_JOINTS if n not in names]
    if missing:
        raise RetargetError(f"retarget: source skeleton lacks joints {missing}")
    idx = [names.index(n) for n in SOURCE_JOINTS]
    return SourceMotion(glob_p[:, idx], glob_r[:, idx])


def _reference(src: SourceMotion, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """World reference direction (F, 3) of a kind and a mask (F,) of frames where it is well defined."""
    f = src.positions.shape[0]
    if kind == "shoulder_line":
        return src.p("UpperArm_L") - src.p("UpperArm_R"), np.ones(f, bool)
    if kind == "chest_up":
        return src.p("Neck") - src.p("Chest"), np.ones(f, bool)
    side = kind[-1]
    if kind.startswith("knee"):
        a, b, c = f"UpperLeg_{side}", f"LowerLeg_{side}", f"Foot_{side}"
    else:
        a, b, c = f"UpperArm_{side}", f"LowerArm_{side}", f"Hand_{side}"
    u = src.p(b) - src.p(a)
    w = src.p(c) - src.p(b)
    n = np.cross(u, w)
    sin = np.linalg.norm(n, axis=-1) / (np.linalg.norm(u, axis=-1) * np.linalg.norm(w, axis=-1))
    cos = np.sum(u * w, axis=-1)
    bent = (sin > np.sin(np.deg2rad(BEND_MIN_DEG))) | (cos < 0)
    return n, bent


def calibration_terms(src: SourceMotion) -> dict[str, tuple[np.ndarray, int]]:
    """Per calibrated joint: sum over usable frames of Q_j^T r_j (unit) and the frame count."""
    out = {}
    for body, (sj, _child, kind) in CALIBRATED.items():
        r, ok = _reference(src, kind)
        r = r[ok]
        r = r / np.linalg.norm(r, axis=-1, keepdims=True)
        local = np.einsum("fba,fb->fa", src.q(sj)[ok], r)  # Q^T r, (n, 3)
        out[body] = (local.sum(0), int(ok.sum()))
    return out


@dataclass
class Calibration:
    axes: dict[str, np.ndarray]  # body joint -> unit axis in its source joint's local frame
    frames: dict[str, int]
    spread_deg: dict[str, float]  # mean angle between Q^T r and the axis over the usable frames


def finish_calibration(terms: list[dict[str, tuple[np.ndarray, int]]]) -> Calibration:
    axes, frames = {}, {}
    for body in CALIBRATED:
        tot = sum(t[body][0] for t in terms)
        cnt = sum(t[body][1] for t in terms)
        if cnt == 0:
            raise RetargetError(f"retarget: no calibration frames for {body}")
        axes[body] = tot / np.linalg.norm(tot)
        frames[body] = cnt
    return Calibration(axes, frames, {})


def calibration_spread(cal: Calibration, src: SourceMotion) -> dict[str, tuple[float, int]]:
    """Sum of angles (deg) between each usable frame's Q^T r and the calibrated axis, and the count."""
    out = {}
    for body, (sj, _child, kind) in CALIBRATED.items():
        r, ok = _reference(src, kind)
        r = r[ok] / np.linalg.norm(r[ok], axis=-1, keepdims=True)
        local = np.einsum("fba,fb->fa", src.q(sj)[ok], r)
        ang = np.degrees(np.arccos(np.clip(local @ cal.axes[body], -1, 1)))
        out[body] = (float(ang.sum()), int(ok.sum()))
    return out


def leg_length(rest_joints: np.ndarray) -> float:
    j = JOINT_INDEX
    r = rest_joints
    return float(
        np.linalg.norm(r[j["left_knee"]] - r[j["left_hip"]]) + np.linalg.norm(r[j["left_ankle"]] - r[j["left_knee"]])
    )


def source_leg_length(src: SourceMotion) -> float:
    a = np.linalg.norm(src.p("LowerLeg_L") - src.p("UpperLeg_L"), axis=-1)
    b = np.linalg.norm(src.p("Foot_L") - src.p("LowerLeg_L"), axis=-1)
    return float(np.median(a + b))


def finger_pose() -> np.ndarray:
    """Local rotations (52, 3, 3) that are identity except the fingers' relaxed curl."""
    out = np.broadcast_to(np.eye(3), (NUM_JOINTS, 3, 3)).copy()
    for side, sign in (("left", -1.0), ("right", 1.0)):
        # fingers point along +x (left) / -x (right) in the T-pose, palm down: curling towards the
        # palm (-y) is a rotation about +z by -angle (left) / +angle (right)
        for finger in ("index", "middle", "pinky", "ring", "thumb"):
            for k, deg in enumerate(FINGER_CURL_DEG, start=1):
                a = np.deg2rad(sign * deg * (0.5 if finger == "thumb" else 1.0))
                c, s = np.cos(a), np.sin(a)
                out[JOINT_INDEX[f"{side}_{finger}{k}"]] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    return out


def _rest_secondary(rest: np.ndarray, body: str) -> np.ndarray:
    j = JOINT_INDEX
    if body == "pelvis":
        return rest[j["spine1"]] - rest[j["pelvis"]]
    if body == "spine1":
        return _unit(rest[j["left_hip"]] - rest[j["right_hip"]]) + _unit(
            rest[j["left_shoulder"]] - rest[j["right_shoulder"]])
    if body in ("spine2", "spine3"):
        return rest[j["left_shoulder"]] - rest[j["right_shoulder"]]
    return np.array(REST_REFERENCE[CALIBRATED[body][2]])


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def world_rotations(src: SourceMotion, rest: np.ndarray, cal: Calibration) -> np.ndarray:
    """World rotations G (F, 22, 3, 3) of body joints 0..21 from a source motion (already in Z up)."""
    j = JOINT_INDEX
    f = src.positions.shape[0]
    g = np.zeros((f, 22, 3, 3))
    hip_line = src.p("UpperLeg_L") - src.p("UpperLeg_R")
    sh_line = src.p("UpperArm_L") - src.p("UpperArm_R")
    # pelvis: primary = hip line (x in the rest frame), secondary = spine direction
    f_src = frame_from(hip_line, src.p("Spine") - src.p("Hips"))
    f_rest = frame_from(rest[j["left_hip"]] - rest[j["right_hip"]], _rest_secondary(rest, "pelvis"))
    g[:, 0] = f_src @ f_rest.T
    for body, (child, (a, b)) in PRIMARY.items():
        d = src.p(b) - src.p(a)
        if body == "spine1":
            s = _unit(hip_line) + _unit(sh_line)
        elif body in ("spine2", "spine3"):
            s = sh_line
        else:
            s = np.einsum("fab,b->fa", src.q(CALIBRATED[body][0]), cal.axes[body])
        f_src = frame_from(d, s)
        f_rest = frame_from(rest[j[child]] - rest[j[body]], _rest_secondary(rest, body))
        g[:, j[body]] = f_src @ f_rest.T
    for body, (sj, sparent, bparent) in LEAVES.items():
        # G_leaf = Q_leaf Q_parent^T G_parent: the source's parent-relative rotation in our parent's frame
        g[:, j[body]] = src.q(sj) @ np.swapaxes(src.q(sparent), 1, 2) @ g[:, j[bparent]]
    return g


def to_world(src: SourceMotion, scale: float) -> SourceMotion:
    """Source in cm, Y up -> metres * scale, Z up (rotations get the same change of axes)."""
    p = np.einsum("ab,fjb->fja", A_YUP_TO_ZUP, src.positions) * (0.01 * scale)
    r = np.einsum("ab,fjbc->fjac", A_YUP_TO_ZUP, src.rotations)
    return SourceMotion(p, r)


FOOT_JOINTS = ("left_ankle", "right_ankle", "left_foot", "right_foot")
CONTACT_SPEED = 0.20  # m/s: a foot joint slower than this (and low) is in contact


def sole_heights(positions: np.ndarray, rest: np.ndarray, sole_y: float) -> np.ndarray:
    """Per frame and foot joint (F, 4): height of the sole below that joint, estimated as the joint's
    world z minus its rest height above the sole (rest y - sole_y)."""
    idx = [JOINT_INDEX[n] for n in FOOT_JOINTS]
    return positions[:, idx, 2] - (rest[idx, 1] - sole_y)


def foot_speed(positions: np.ndarray, fps: float, idx: list[int] | None = None) -> np.ndarray:
    """Horizontal speed (F, 4) of the foot joints, m/s (central differences, edges one-sided)."""
    idx = [JOINT_INDEX[n] for n in FOOT_JOINTS] if idx is None else idx
    xy = positions[:, idx, :2]
    if len(xy) < 2:
        return np.zeros(xy.shape[:2])
    v = np.gradient(xy, axis=0) * fps
    return np.linalg.norm(v, axis=-1)


@dataclass
class Retargeted:
    rotations: np.ndarray  # (F, 52, 3, 3): 0 = global orientation, 1.. local
    trans: np.ndarray  # (F, 3)
    positions: np.ndarray  # (F, 52, 3) our body's joints, world
    source: np.ndarray  # (F, 21, 3) scaled source joints, world (after the same ground shift)
    ground_shift: float  # metres added to z


def retarget(src_cm: SourceMotion, rest: np.ndarray, cal: Calibration, sole_y: float, fps: float,
             scale: float | None = None) -> Retargeted:
    """Source joints (cm, Y up) -> our body's rotations and translation (world Z up, metres).

    rest: our rest joints (52, 3); sole_y: body-frame y of the rest mesh's soles; scale defaults to
    our leg length / the source's.
    """
    from ..geometry.kinematics import forward_kinematics

    if rest.shape != (NUM_JOINTS, 3):
        raise RetargetError(f"retarget: rest joints must be (52, 3), got {rest.shape}")
    if scale is None:
        scale = leg_length(rest) / (0.01 * source_leg_length(src_cm))
    src = to_world(src_cm, scale)
    f = src.positions.shape[0]
    g = world_rotations(src, rest, cal)  # (F, 22, 3, 3)
    rots = np.broadcast_to(finger_pose(), (f, NUM_JOINTS, 3, 3)).copy()
    rots[:, 0] = g[:, 0]
    for k in range(1, 22):
        rots[:, k] = np.swapaxes(g[:, PARENTS[k]], 1, 2) @ g[:, k]  # R_k = G_parent^T G_k
    j = JOINT_INDEX
    hip_c_src = 0.5 * (src.p("UpperLeg_L") + src.p("UpperLeg_R"))  # (F, 3)
    hip_c_rest = 0.5 * (rest[j["left_hip"]] + rest[j["right_hip"]]) - rest[0]
    trans = hip_c_src - np.einsum("fab,b->fa", g[:, 0], hip_c_rest)
    _, pos = forward_kinematics(rest, PARENTS, rots, trans)
    pos = pos.numpy()
    # ground: median lowest sole height over frames where some foot joint is slow (contact)
    soles = sole_heights(pos, rest, sole_y)  # (F, 4)
    speed = foot_speed(pos, fps)
    low = soles.min(1)
    slow = (speed < CONTACT_SPEED).any(1)
    shift = -float(np.median(low[slow] if slow.any() else low))
    trans = trans + [0.0, 0.0, shift]
    pos = pos + [0.0, 0.0, shift]
    src_pos = src.positions + [0.0, 0.0, shift]
    return Retargeted(rots, trans, pos, src_pos, shift)
