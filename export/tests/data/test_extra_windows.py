"""Continuation windows, synthesized transitions (pose-matched splice + inertialization), junction filter."""

import math

import numpy as np
import pytest
import torch

from export.data import extra_windows as ew
from export.data import splice as sp
from export.geometry import frame as frame_mod
from export.geometry import rotations as R
from export.geometry.kinematics import forward_kinematics_frames
from export.geometry.skeleton import PARENTS
from export.tests.data.rest_skeleton import symmetric_rest

REST = symmetric_rest({
    "left_hip": (0.09, -0.05, 0), "spine1": (0, 0.1, 0), "left_knee": (0.09, -0.45, 0),
    "spine2": (0, 0.25, 0), "left_ankle": (0.09, -0.85, 0), "spine3": (0, 0.35, 0),
    "left_foot": (0.09, -0.89, 0.12), "neck": (0, 0.5, 0), "left_collar": (0.05, 0.45, 0),
    "head": (0, 0.6, 0), "left_shoulder": (0.17, 0.45, 0), "left_elbow": (0.42, 0.45, 0),
    "left_wrist": (0.65, 0.45, 0)}, finger_x=0.7)


def joints_fn(frames):
    return forward_kinematics_frames(torch.from_numpy(np.asarray(frames, np.float64)),
                                     torch.as_tensor(REST, dtype=torch.float64), PARENTS)[1].numpy()


def motion(n, speed=0.0, yaw=0.0, swing=0.3, freq=0.4, phase=0.0, origin=(0.0, 0.0)):
    """Upright body facing `yaw`, walking forward at `speed` m/s with hips swinging (n, 315) float32."""
    t = np.arange(n)
    rots = np.tile(np.eye(3), (n, 52, 1, 1))
    up = R.rot_z(torch.tensor(yaw, dtype=torch.float64)) @ R.rot_x(torch.tensor(math.pi / 2, dtype=torch.float64))
    rots[:, 0] = up.numpy()
    ang = swing * np.sin(freq * t + phase)
    for j, sgn in ((1, 1.0), (2, -1.0)):
        rots[:, j] = R.rot_x(torch.tensor(sgn * ang)).numpy()
    fwd = up.numpy() @ np.array([0.0, 0.0, 1.0])  # the rest body faces +Z
    trans = np.zeros((n, 3))
    trans[:, :2] = np.array(origin) + (t[:, None] * speed / 20.0) * fwd[None, :2]
    trans[:, 2] = 0.0
    return frame_mod.pack(torch.from_numpy(rots), torch.from_numpy(trans)).numpy().astype(np.float32)


def seq(id_, segments, split="train", junctions=(), n=None):
    return {"id": id_, "start": 0, "length": n or segments[-1]["end"], "split": split, "style": "normal",
            "mirrored": False, "dataset": 1, "junctions": list(junctions), "segments": segments}


def test_continuation_of_a_walk_has_the_walk_label_both_sides_and_its_target_travels():
    m = motion(300, speed=1.2)
    s = seq(0, [{"start": 0, "end": 300, "label": "walk"}])
    rows = ew.continuation_windows([s], per_label=20)
    assert len(rows) >= 5
    for r in rows:
        assert r["label_p"] == r["label_c"] == "walk" and r["kind"] == "continuation"
        end = r["start"] + r["len_p"] + r["len_t"] + r["len_c"]
        assert 0 <= r["start"] and end <= 300 and r["len_p"] >= ew.MIN_PREV and r["len_c"] >= ew.MIN_CURR
        c = m[r["start"] + r["len_p"] + r["len_t"]: end]
        travel = np.linalg.norm(c[-1, 312:314] - c[0, 312:314])
        assert travel == pytest.approx(1.2 * (len(c) - 1) / 20.0, rel=1e-4)  # S_c's pelvis travels


def test_continuations_avoid_gappy_junctions_and_other_splits():
    s = seq(0, [{"start": 0, "end": 200, "label": "walk"}],
            junctions=[{"frame": 100, "root_cm": 4.0, "pose_cm": 0.5}])
    rows = ew.continuation_windows([s], per_label=50)
    assert rows and all(not (r["start"] < 100 < r["start"] + r["len_p"] + r["len_t"] + r["len_c"]) for r in rows)
    assert ew.continuation_windows([seq(0, s["segments"], split="test")]) == []
    assert not ew.junction_ok({"kind": "junction", "gap_root_cm": 2.0, "gap_pose_cm": 0.1})
    assert ew.junction_ok({"kind": "junction", "gap_root_cm": 1.0, "gap_pose_cm": 1.0})
    assert ew.junction_ok({"kind": "phase", "gap_root_cm": 9.0, "gap_pose_cm": 9.0})


def test_categories():
    assert ew.synthetic_category("wave-left-hand", "bow") == "gesture_to_gesture"
    assert ew.synthetic_category("walk", "stand") == "locomotion_to_stand"
    assert ew.synthetic_category("stand", "run") == "stand_to_locomotion"
    assert ew.synthetic_category("run", "kick") == "locomotion_to_gesture"
    assert ew.synthetic_category("bow", "walk") == "gesture_to_locomotion"
    assert ew.synthetic_category("walk", "run") == "locomotion_to_locomotion"
    assert ew.synthetic_category("stand", "bow") is None and ew.synthetic_category("walk", "walk") is None


def test_splice_is_continuous_at_both_ends_and_matches_phase_and_facing():
    a = motion(80, speed=1.0, yaw=0.3, phase=0.0)
    b = motion(80, speed=1.0, yaw=-1.2, phase=1.3, origin=(5.0, -3.0))  # elsewhere, facing elsewhere, out of phase
    s = sp.splice(a, b, joints_fn, 10, 20)
    out = np.concatenate([a[:s.cut_a + 1], s.frames])
    j = joints_fn(out)[:, :22]
    step = np.linalg.norm(j[1:] - j[:-1], axis=-1).mean(1)  # (N-1,) mean joint step, m
    seam = s.cut_a  # step from the last A frame to the first spliced one
    clip = np.median(step[:seam])
    assert step[seam] < 1.5 * clip + 1e-3  # continuous at the start
    # the same gait: the cut keeps the leg phase, so the spliced motion is B aligned, B itself after the blend
    b_al = sp.align(b, s.cut_b, a[s.cut_a])
    assert np.allclose(s.frames[sp.BLEND:], b_al[s.cut_b + 1 + sp.BLEND:], atol=1e-5)
    ja = joints_fn(b_al)
    assert np.allclose(j[seam + sp.BLEND + 1:], ja[s.cut_b + sp.BLEND + 1:, :22], atol=1e-4)  # continuous at the end
    # facing and position carried over from A at the cut
    yaw = lambda f: float(R.yaw_zyx(frame_mod.global_rotation(torch.from_numpy(f.astype(np.float64)))))  # noqa: E731
    assert yaw(b_al[s.cut_b]) == pytest.approx(yaw(a[s.cut_a]), abs=1e-6)
    assert np.allclose(b_al[s.cut_b, 312:314], a[s.cut_a, 312:314], atol=1e-6)
    assert s.cost < 1e-2  # the same gait at some phase: matched


def test_decay_starts_at_the_offset_with_its_velocity_and_ends_at_zero():
    x0, v0 = np.array([1.0, -2.0]), np.array([0.1, 0.3])
    k = np.array([0.0, 1e-4, 10.0, 12.0])
    d = sp.decay(x0, v0, k, blend=10)
    assert np.allclose(d[0], x0) and np.allclose(d[2:], 0.0)
    assert np.allclose((d[1] - d[0]) / 1e-4, v0, atol=1e-3)


def test_synthetic_windows_are_flagged_train_only_and_continuous():
    a = motion(90, speed=0.0, swing=0.05)
    b = motion(90, speed=1.0)
    mot = np.concatenate([a, b])
    seqs = [seq(0, [{"start": 0, "end": 90, "label": "stand"}]),
            {**seq(1, [{"start": 0, "end": 90, "label": "walk"}]), "start": 90},
            {**seq(2, [{"start": 0, "end": 90, "label": "walk"}], split="test"), "start": 90}]
    rows, m = ew.synthetic_windows(seqs, mot, joints_fn, ["stand", "walk"], per_pair=2, log=lambda s: None)
    assert {(r["label_p"], r["label_c"]) for r in rows} == {("stand", "walk"), ("walk", "stand")}
    for r in rows:
        assert r["synthetic"] is True and r["kind"] == "synthetic" and r["split"] == "train"
        assert r["source"]["seq_b"] != 2 and r["source"]["seq_a"] != 2  # test sequences are never sources
        w = m[r["start"]: r["start"] + r["len_p"] + r["len_t"] + r["len_c"]]
        j = joints_fn(w)[:, :22]
        step = np.linalg.norm(j[1:] - j[:-1], axis=-1).mean(1)
        assert step.max() < 0.1  # no pop anywhere (walking 1 m/s = 5 cm per frame)
    c = ew.counts([], rows)
    assert c["synthetic"] == {"locomotion_to_stand": 2, "stand_to_locomotion": 2}
