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


def test_markdown_has_finished_columns_only_when_measured():
    row = {"reference_split": "test", "skate_gen": 0.2, "skate_real": 0.1, "skate_ratio": 2.0,
           "ankle_lift_gen_m": 0.04, "ankle_lift_real_m": 0.12, "ankle_lift_ratio": 0.33}
    r = {"actor_first_step": {"walk": dict(row)}, "samples": 4, "sequences": 1,
         "timeline": {"chips": 0, "travel_ratio": 0.5, "per_label_ratio": {}, "real_speed_m_s": {}}}
    assert "| walk | test | 0.200 | 0.100 | 2.00 | 4.0 | 12.0 | 0.33 | - | - |" in lo.to_markdown(r, "b")
    r["actor_first_step"]["walk"].update(skate_ratio_finished=0.7, ankle_lift_ratio_finished=0.34)
    assert "| 0.33 | 0.70 | 0.34 |" in lo.to_markdown(r, "b")
