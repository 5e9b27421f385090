"""Writes tests/fixtures/amass_walk_30fps.npz: a small AMASS-style motion for the page tests.

45 frames at 30 fps (1.5 s): an upright body (global orientation Rx(+90 deg), facing world -Y)
stepping forward along -Y at 0.8 m/s while swinging its arms and bending its knees. Saved with
plain numpy `np.savez` (float64, uncompressed), the way AMASS files are written.
Run: python3 tests/e2e/make_fixture.py
"""
import pathlib

import numpy as np

N, FPS = 45, 30.0
t = np.arange(N) / FPS
phase = 2 * np.pi * 1.2 * t  # 1.2 strides per second
poses = np.zeros((N, 156))
poses[:, 0] = np.pi / 2  # global orientation: Rx(+90 deg), upright facing -Y


def joint(j, axis, angle):
    poses[:, 3 * j + axis] = angle


joint(1, 0, -0.45 * np.sin(phase))  # left hip swings about the body x axis
joint(2, 0, 0.45 * np.sin(phase))  # right hip in antiphase
joint(4, 0, 0.6 * np.clip(np.sin(phase + 1.2), 0, None))  # knees bend
joint(5, 0, 0.6 * np.clip(-np.sin(phase + 1.2), 0, None))
joint(16, 2, -1.2 + 0.0 * t)  # arms down from the T-pose (left shoulder about z)
joint(17, 2, 1.2 + 0.0 * t)
joint(16, 0, 0.5 * np.sin(phase))  # and swinging opposite to the legs
joint(17, 0, -0.5 * np.sin(phase))
joint(18, 1, 0.5)  # elbows slightly bent
joint(19, 1, -0.5)
trans = np.zeros((N, 3))
trans[:, 1] = -0.8 * t  # forward = world -Y
trans[:, 2] = 0.89 + 0.015 * np.cos(2 * phase)  # pelvis height of the default body, bobbing
out = pathlib.Path(__file__).resolve().parents[1] / 'fixtures' / 'amass_walk_30fps.npz'
np.savez(out, poses=poses, trans=trans, mocap_framerate=np.float64(FPS), gender=np.array('neutral'))
print(out, out.stat().st_size, 'bytes')
