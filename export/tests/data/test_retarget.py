"""Retargeting a synthetic source built from a known pose of our own skeleton must give that pose back.

The synthetic source rig has the Bandai-Namco joints at our joints' places (Chest = spine2, spine3 on the
chest -> neck line) and arbitrary joint frames B_j rigidly attached to the bones (leaves share their
parent's frame, as in the Bandai rig at rest). Knees, elbows, ankles and the neck bend about one axis each;
the spine bends forwards and backwards; collars and spine3 stay at rest; the rest is random.
The legs lie in planes x = const and the arms in the plane y = const, so the bend normals are exact.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from export.data import retarget as rt
from export.data.retarget_metrics import proportioned_source, retarget_metrics
from export.geometry.kinematics import forward_kinematics
from export.geometry.skeleton import JOINT_INDEX as J
from export.geometry.skeleton import PARENTS
from export.tests.data.rest_skeleton import symmetric_rest

BODY_OF = {"Hips": "pelvis", "Spine": "spine1", "Chest": "spine2", "Neck": "neck", "Head": "head",
           "Shoulder_L": "left_collar", "UpperArm_L": "left_shoulder", "LowerArm_L": "left_elbow",
           "Hand_L": "left_wrist", "Shoulder_R": "right_collar", "UpperArm_R": "right_shoulder",
           "LowerArm_R": "right_elbow", "Hand_R": "right_wrist", "UpperLeg_L": "left_hip",
           "LowerLeg_L": "left_knee", "Foot_L": "left_ankle", "Toes_L": "left_foot", "UpperLeg_R": "right_hip",
           "LowerLeg_R": "right_knee", "Foot_R": "right_ankle", "Toes_R": "right_foot"}
LEAF_PARENT = {"Head": "Neck", "Hand_L": "LowerArm_L", "Hand_R": "LowerArm_R", "Toes_L": "Foot_L", "Toes_R": "Foot_R"}


def _rest():
    return symmetric_rest({
        "left_hip": (0.09, -0.05, 0), "spine1": (0, 0.1, -0.02), "left_knee": (0.09, -0.45, 0.01),
        "spine2": (0, 0.22, -0.02), "left_ankle": (0.09, -0.85, -0.02), "spine3": (0, 0.32, -0.02),
        "left_foot": (0.09, -0.9, 0.1), "neck": (0, 0.5, -0.02), "left_collar": (0.03, 0.45, 0.02),
        "head": (0, 0.62, 0.0), "left_shoulder": (0.17, 0.45, -0.01), "left_elbow": (0.42, 0.45, -0.02),
        "left_wrist": (0.66, 0.45, -0.02)}, finger_x=0.72)


def _axis_rot(axis, ang):
    return Rotation.from_rotvec(np.outer(ang, axis)).as_matrix()


def _pose(f, rng):
    rots = np.broadcast_to(rt.finger_pose(), (f, 52, 3, 3)).copy()
    ball = lambda s: Rotation.from_rotvec(rng.normal(scale=s, size=(f, 3))).as_matrix()  # noqa: E731
    rots[:, 0] = _axis_rot([1, 0, 0], np.full(f, np.pi / 2)) @ ball(0.3)  # upright (Y up -> Z up), varied
    for n in ("spine1", "spine2"):  # bending without twist: the spine twist rule is exact only then
        rots[:, J[n]] = _axis_rot([1, 0, 0], rng.uniform(-0.5, 0.5, f))
    for n in ("left_hip", "right_hip", "left_shoulder", "right_shoulder",
              "head", "left_wrist", "right_wrist", "left_foot", "right_foot"):
        rots[:, J[n]] = ball(0.4)
    bend = lambda lo, hi: rng.uniform(lo, hi, f)  # noqa: E731
    for side in ("left", "right"):
        rots[:, J[f"{side}_knee"]] = _axis_rot([1, 0, 0], bend(0.5, 1.8))  # shin swings backwards
        rots[:, J[f"{side}_ankle"]] = _axis_rot([1, 0, 0], bend(-0.4, 0.4))
    rots[:, J["left_elbow"]] = _axis_rot([0, -1, 0], bend(0.5, 2.0))  # forearm swings forwards
    rots[:, J["right_elbow"]] = _axis_rot([0, 1, 0], bend(0.5, 2.0))
    rots[:, J["neck"]] = _axis_rot([1, 0, 0], bend(-0.3, 0.3))
    trans = rng.normal(scale=0.5, size=(f, 3)) + [0, 0, 1.0]
    return rots, trans


def _synthetic_source(rest, rots, trans, rng):
    g, p = (x.numpy() for x in forward_kinematics(rest, PARENTS, rots, trans))
    frames = {n: Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix() for n in BODY_OF}
    for leaf, par in LEAF_PARENT.items():
        frames[leaf] = frames[par]
    a_t = rt.A_YUP_TO_ZUP.T  # world Z up -> source Y up
    pos = np.stack([p[:, J[BODY_OF[n]]] for n in rt.SOURCE_JOINTS], 1) @ a_t.T * 100.0  # (F, 21, 3) cm
    q = np.stack([a_t @ g[:, J[BODY_OF[n]]] @ frames[n] for n in rt.SOURCE_JOINTS], 1)  # (F, 21, 3, 3)
    return rt.SourceMotion(pos, q), g, p


def test_frame_from_maps_rest_bone_onto_target():
    rng = np.random.default_rng(0)
    d0, s0, d, s = rng.normal(size=(4, 3))
    g = rt.frame_from(d, s) @ rt.frame_from(d0, s0).T
    np.testing.assert_allclose(g @ (d0 / np.linalg.norm(d0)), d / np.linalg.norm(d), atol=1e-12)
    np.testing.assert_allclose(g @ g.T, np.eye(3), atol=1e-12)


def test_synthetic_round_trip_recovers_pose_and_positions():
    rng = np.random.default_rng(3)
    rest = _rest()
    rots, trans = _pose(40, rng)
    src, g_true, p_true = _synthetic_source(rest, rots, trans, rng)
    cal = rt.finish_calibration([rt.calibration_terms(src)])
    res = rt.retarget(src, rest, cal, sole_y=-0.95, fps=20.0)
    assert rt.leg_length(rest) == pytest.approx(0.01 * rt.source_leg_length(src))
    np.testing.assert_allclose(res.rotations, rots, atol=1e-6)
    np.testing.assert_allclose(res.positions - [0, 0, res.ground_shift], p_true, atol=1e-6)
    m = retarget_metrics(res, rest, -0.95, 20.0)
    assert m["mpjpe_cm"] < 1e-4


def test_ground_shift_puts_contact_soles_on_zero():
    rng = np.random.default_rng(4)
    rest = _rest()
    rots, trans = _pose(30, rng)
    rots[:, 0] = _axis_rot([1, 0, 0], np.full(30, np.pi / 2))  # standing still, upright
    rots[:, 1:22] = np.eye(3)
    trans[:] = [0.0, 0.0, 0.7]
    src, _, _ = _synthetic_source(rest, rots, trans, rng)
    cal = rt.finish_calibration([rt.calibration_terms(_synthetic_source(rest, *_pose(40, rng), rng)[0])])
    res = rt.retarget(src, rest, cal, sole_y=-0.95, fps=20.0)
    soles = rt.sole_heights(res.positions, rest, -0.95)
    assert abs(soles.min()) < 1e-6  # the lowest foot joint's sole is on z = 0
    np.testing.assert_allclose(res.trans[:, 2], 0.95, atol=1e-6)  # pelvis at its rest height above the soles


def test_missing_source_joint_is_named():
    with pytest.raises(rt.RetargetError, match="Toes_R"):
        rt.source_from_fk(rt.SOURCE_JOINTS[:-1], np.zeros((1, 20, 3)), np.zeros((1, 20, 3, 3)))


def test_error_is_measured_against_the_source_in_our_proportions():
    """A source whose bones have other lengths (same directions) retargets without error once the
    source is scaled to our proportions bone by bone; the uniform leg-length scaling keeps the
    proportion difference in its error. The trunk (pelvis, spine, chest and their branches) is scaled by
    one factor: there a length change also changes the angles between sibling bones, and our spine1-3
    are one source Chest, so no rotation can take it out (on the real skeletons that part stays in the
    error). Limb and neck bones get a factor each."""
    rng = np.random.default_rng(5)
    rest = _rest()
    limbs = {J[f"{s}_{n}"] for s in ("left", "right")
             for n in ("knee", "ankle", "foot", "shoulder", "elbow", "wrist")} | {J["head"]}
    other = np.zeros_like(rest)  # the source skeleton: each limb bone of ours scaled by its own factor
    for k in range(1, 52):
        f = rng.uniform(0.6, 1.4) if k in limbs else 1.2
        other[k] = other[PARENTS[k]] + f * (rest[k] - rest[PARENTS[k]])
    rots, trans = _pose(30, rng)
    src, _, _ = _synthetic_source(other, rots, trans, rng)
    cal = rt.finish_calibration([rt.calibration_terms(src)])
    res = rt.retarget(src, rest, cal, sole_y=-0.95, fps=20.0)
    m = retarget_metrics(res, rest, -0.95, 20.0)
    assert m["mpjpe_cm"] < 1e-3
    assert m["mpjpe_uniform_cm"] > 1.0
    # with equal proportions the two targets coincide
    same, _, _ = _synthetic_source(rest, rots, trans, rng)
    res = rt.retarget(same, rest, cal, sole_y=-0.95, fps=20.0)
    prop = proportioned_source(res.source, rest)
    src_idx = [rt.SOURCE_JOINTS.index(s) for s in rt.POSITION_MAP.values()]
    np.testing.assert_allclose(prop, res.source[:, src_idx], atol=1e-9)
