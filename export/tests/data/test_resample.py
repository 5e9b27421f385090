import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from export.data.resample import resample_motion, sample_times


def test_30_to_20_fps_sample_times():
    np.testing.assert_allclose(sample_times(7, 30, 20), [0, 1.5, 3, 4.5, 6])
    assert len(sample_times(8, 30, 20)) == 5  # 7.5 would be past the last frame
    with pytest.raises(ValueError, match="resample"):
        sample_times(0, 30, 20)


def test_slerp_is_uniform_rotation_and_translation_is_linear():
    f = 31
    ang = np.deg2rad(3.0) * np.arange(f)  # constant 90 deg/s about z at 30 fps
    rots = Rotation.from_euler("z", ang[:, None]).as_matrix()[:, None]  # (F, 1, 3, 3)
    trans = np.stack([np.arange(f) * 0.1, np.zeros(f), np.ones(f)], 1)[:, None]  # (F, 1, 3)
    t20, r20 = resample_motion(trans, rots, 30.0, 20.0)
    assert r20.shape == (21, 1, 3, 3) and t20.shape == (21, 1, 3)
    got = Rotation.from_matrix(r20[:, 0]).as_euler("xyz")[:, 2]
    np.testing.assert_allclose(got, np.deg2rad(4.5) * np.arange(21), atol=1e-9)  # 1.5 input frames per output
    np.testing.assert_allclose(t20[:, 0, 0], 0.15 * np.arange(21), atol=1e-12)


def test_slerp_takes_the_short_way():
    a = Rotation.from_euler("z", [[170], [-170]], degrees=True).as_matrix()[:, None]
    _, r = resample_motion(np.zeros((2, 1, 3)), a, 2.0, 4.0)  # a sample halfway
    mid = Rotation.from_matrix(r[1, 0]).as_euler("xyz", degrees=True)[2]
    assert abs(abs(mid) - 180.0) < 1e-6
