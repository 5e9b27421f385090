"""Locomotion figures on constructed joints: ankle lift, pelvis travel."""

import numpy as np

from export.evaluation import locomotion as lo


def walker(t=40, speed=1.0, lift=0.1):
    j = np.zeros((t, 22, 3))
    j[:, 0, 0] = np.arange(t) * speed / lo.FPS
    j[:, 0, 2] = 0.9
    ph = np.arange(t) * 0.5
    j[:, 7, 2] = 0.08 + lift * np.clip(np.sin(ph), 0, None)
    j[:, 8, 2] = 0.08 + lift * np.clip(np.sin(ph + np.pi), 0, None)
    return j


def test_ankle_lift_and_travel():
    w = walker(41, 1.2, 0.1)
    assert abs(lo.ankle_lift(w) - 0.1) < 2e-3
    assert abs(lo.travel(w) - 1.2 * 40 / lo.FPS) < 1e-9
    glide = walker(41, 1.2, 0.0)
    assert lo.ankle_lift(glide) == 0.0 and lo.travel(glide) > 2.0
