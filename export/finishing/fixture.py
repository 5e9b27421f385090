"""Constructed motions for finishing (the Python tests and tests/fixtures/finish.json, which the
TypeScript asserts to 1e-5: tests/unit/core/finishParity.test.ts).

The fixture motion, on the body asset's skeleton, four steps of 16 frames:
  step 0: knees bent, the body 4 cm under the floor and drifting 0.3 cm per frame (planted feet slide);
  step 1 (transition 8): a seam pop (4 cm sideways, the left shoulder turned 0.5 rad), then 6 cm under;
  step 2 (transition 10): another pop and sway; the spine and arms move throughout;
  step 3 (transition 8): continues step 2 with no pop (an already continuous seam: left alone); from
  frame 40 the legs straighten and the body glides 12 cm on, so the planted feet's pins end out of the
  legs' reach (the reach clamp, contacts.reachPin, and the steps it starts, STEP_FRAMES: 3 in case "all").
"""

from __future__ import annotations

import hashlib

import numpy as np

from ..body.asset import load_body
from .finish import finish_body, finish_motion
from .kernels import axis_angle_to_matrix, forward_kinematics

STEPS = [(0, 0), (16, 8), (32, 10), (48, 8)]
T = 64


def pose(bend: float = 0.0) -> np.ndarray:
    """Axis-angle (52, 3): upright in the world (Rx(+90 deg)), hips/knees/ankles bent by `bend` (feet flat)."""
    p = np.zeros((52, 3))
    p[0, 0] = np.pi / 2
    p[[1, 2], 0] = -bend
    p[[4, 5], 0] = 2 * bend
    p[[7, 8], 0] = -bend
    return p


def to_frame(aa: np.ndarray, trans) -> np.ndarray:
    """(52, 3) axis-angle + translation -> a 315-d frame (float32), 6D = the first two matrix rows."""
    f = np.zeros(315)
    for k in range(52):
        f[6 * k:6 * k + 6] = axis_angle_to_matrix(aa[k])[:2].reshape(6)
    f[312:315] = trans
    return f.astype(np.float32)


def standing_height(aa: np.ndarray, rest: np.ndarray, sole_y: float) -> float:
    """Root height that puts the lowest foot-joint sole of a pose on z = 0."""
    _, P = forward_kinematics(to_frame(aa, [0, 0, 0])[None], rest)
    feet = [7, 8, 10, 11]
    return -float(np.min(P[0, feet, 2] - (rest[feet, 1] - sole_y)))


def fixture_motion(rest: np.ndarray, sole_y: float) -> np.ndarray:
    frames = np.zeros((T, 315), np.float32)
    h = standing_height(pose(0.3), rest, sole_y)
    for t in range(T):
        k = 0 if t < 16 else 1 if t < 32 else 2  # step 3 (t >= 48) continues step 2
        u = min(1.0, max(0.0, (t - 40) / 23))  # from frame 40 on: the legs straighten while the body glides on
        ramp = u * u * (3 - 2 * u)
        aa = pose(0.3 + 0.03 * np.sin(t / 5) - 0.27 * ramp)
        aa[3] += [0.05 * np.sin(t / 4), 0.0, 0.03 * np.cos(t / 6)]  # spine1
        aa[16, 2] = -0.2 + 0.1 * np.sin(t / 3) - (0.5 if k == 1 else 0.0)  # left shoulder, pops at seam 1
        aa[17, 2] = 0.2 + 0.1 * np.cos(t / 3) + (0.3 if k == 2 else 0.0)  # right shoulder, pops at seam 2
        aa[0, 2] = 0.02 * k  # a little turn per step
        x = 0.003 * t + (0.0 if k == 0 else 0.01) + 0.12 * ramp  # planted feet end out of the legs' reach
        y = 0.04 * (k == 1) - 0.03 * (k == 2)
        z = h - (0.04 if k == 0 else 0.06 if k == 1 else 0.05)
        frames[t] = to_frame(aa, [x, y, z])
    return frames


CASES = {"all": dict(seams=True, ground=True, feet=True), "seams": dict(seams=True, ground=False, feet=False),
         "ground": dict(seams=False, ground=True, feet=False), "feet": dict(seams=False, ground=False, feet=True)}


def finish_fixture(body_path) -> dict:
    """The fixture on the body asset at body_path (public/models/body.bin)."""
    body = load_body(body_path)
    rest, sole_y = finish_body(body)
    frames = fixture_motion(rest, sole_y)
    out = {"body_sha256": hashlib.sha256(open(body_path, "rb").read()).hexdigest(), "rest_joints": rest.tolist(),
           "sole_y": sole_y, "steps": [list(s) for s in STEPS], "frames": frames.astype(np.float64).tolist(), "cases": {}}
    for name, opt in CASES.items():
        fin, reports = finish_motion(frames, rest, sole_y, STEPS, **opt)
        out["cases"][name] = {"options": opt, "frames": fin.astype(np.float64).tolist(), "reports": reports}
    return out
