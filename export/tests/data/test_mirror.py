import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from export.data.mirror import M, mirror_frames, mirror_label, mirror_rotations
from export.geometry.kinematics import forward_kinematics
from export.geometry.skeleton import JOINT_INDEX, MIRROR, PARENTS


def _symmetric_rest(rng):
    """A random rest skeleton with M J_j = J_m(j) (pelvis, spine, neck, head on x = 0)."""
    rest = np.zeros((52, 3))
    for j in range(1, 52):
        m = MIRROR[j]
        if m == j:
            rest[j] = rest[PARENTS[j]] + [0.0, 0.1, rng.normal() * 0.02]
        elif m > j:
            rest[j] = rest[PARENTS[j]] + rng.normal(size=3) * 0.1
            rest[m] = M @ rest[j]
    return rest


def _motion(rng, f=7):
    rots = Rotation.random(f * 52, random_state=rng.integers(1 << 31)).as_matrix().reshape(f, 52, 3, 3)
    return rots, rng.normal(size=(f, 3))


def test_mirror_twice_is_identity():
    rng = np.random.default_rng(0)
    rots, trans = _motion(rng)
    r2, t2 = mirror_rotations(*mirror_rotations(rots, trans))
    np.testing.assert_allclose(r2, rots, atol=1e-12)
    np.testing.assert_allclose(t2, trans, atol=1e-12)


def test_mirrored_fk_is_reflected_fk():
    rng = np.random.default_rng(1)
    rest = _symmetric_rest(rng)
    rots, trans = _motion(rng)
    _, pos = forward_kinematics(rest, PARENTS, rots, trans)
    _, pos_m = forward_kinematics(rest, PARENTS, *mirror_rotations(rots, trans))
    expected = pos.numpy()[:, MIRROR] @ M.T  # reflect, then left <-> right
    np.testing.assert_allclose(pos_m.numpy(), expected, atol=1e-10)
    # the left wrist of the mirror is where the right wrist was, reflected
    lw, rw = JOINT_INDEX["left_wrist"], JOINT_INDEX["right_wrist"]
    np.testing.assert_allclose(pos_m.numpy()[:, lw, 0], -pos.numpy()[:, rw, 0], atol=1e-10)


def test_mirror_frames_round_trip_and_labels():
    rng = np.random.default_rng(2)
    rots, trans = _motion(rng, 3)
    from export.geometry.frame import pack
    frames = pack(rots, trans).numpy()
    back = mirror_frames(mirror_frames(frames))
    np.testing.assert_allclose(back, frames, atol=1e-9)
    assert mirror_label("wave-left-hand") == "wave-right-hand"
    assert mirror_label("walk-turn-right") == "walk-turn-left"
    assert mirror_label("walk-right") == "walk-left"
    assert mirror_label("bow") == "bow"


def test_bad_shape():
    with pytest.raises(ValueError, match="mirror"):
        mirror_rotations(np.zeros((2, 22, 3, 3)), np.zeros((2, 3)))
