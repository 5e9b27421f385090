"""Motion finishing, the Python twin of src/core/finish (docs/finishing.md): seam inertialization,
re-grounding on foot contacts and foot locking, for display, export and the evaluation's `+finish` rows.

    from export.finishing import finish_motion, finish_body
    rest, sole_y = finish_body(body)                      # a BodyAsset (export.body.asset.load_body)
    out, reports = finish_motion(m.frames, rest, sole_y,   # e.g. an evaluation.rollout.LongMotion
                                 [(s.trans_start, s.action_start - s.trans_start) for s in m.steps])

Same stages, thresholds and order as the TypeScript (finishMotion.ts); causal per step, so finishing a
prefix of steps gives the prefix of the finished whole. numpy float64 inside, float32 out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .kernels import (FOOT_JOINTS, LEG_JOINTS, axis_angle_to_matrix_v, axis_angle_to_quat_v, decay_at, forward_kinematics,
                      matrix_to_quat_v, quat_conj_v, quat_mul_v, quat_to_axis_angle_v, rot6d_to_matrix, solve_leg_ik,
                      write_decay)

FPS = 20.0
# seams (inertialize.ts)
SEAM_MIN_FRAMES, SEAM_MAX_FRAMES, SEAM_SETTLE_FRAMES = 6, 20, 3
# a seam whose raw frames s .. s+K each move the joints (mean) at most this times the step s-2 -> s-1 is left alone
# (it slows down without a pop; inertialize.ts SEAM_CONTINUOUS_RATIO says why 0.5 and not 1.2)
SEAM_CONTINUOUS_RATIO = 0.5
# contacts (contacts.ts): sole height above the ground estimate (m) and horizontal speed (m/s)
CONTACT_ON_HEIGHT, CONTACT_OFF_HEIGHT = 0.05, 0.07
CONTACT_ON_SPEED, CONTACT_OFF_SPEED = 0.50, 0.80
LOCK_LEASH = 0.30
# a pin stays within this fraction of the leg's length (hip - knee - ankle) of the hip
LOCK_REACH = 1.0
# foot lock blend (frames)
FOOT_BLEND_IN, FOOT_BLEND_OUT = 2, 5
# a fully locked foot whose pin leaves the leg's reach steps instead of sliding (contacts.ts, `STEP_FRAMES`):
# over STEP_FRAMES frames it moves from the pin to the generated ankle, lifted by STEP_LIFT * sin(pi u);
# one foot at a time (while the other steps, the reach clamp pulls the pin along); STEP_FRAMES 0: no steps
STEP_FRAMES, STEP_LIFT = 4, 0.04


def seam_frames(trans_len: float, step_len: int) -> int:
    """Decay length N: the transition length clamped to [6, 20] frames, at most the step length - 1."""
    n = min(SEAM_MAX_FRAMES, max(SEAM_MIN_FRAMES, int(math.floor(trans_len + 0.5))))
    return max(1, min(n, step_len - 1))


def settle_frames(step_len: int) -> int:
    return max(0, min(SEAM_SETTLE_FRAMES, step_len - 2))


def finish_body(body) -> tuple[np.ndarray, float]:
    """(rest joints (52, 3), sole_y) of a BodyAsset: sole_y = the lowest rest vertex's body-frame y."""
    return np.asarray(body.rest_joints, dtype=np.float64), float(np.min(np.asarray(body.positions)[:, 1]))


def _steps(steps, T: int) -> list[tuple[int, float]]:
    out = []
    for s in steps:
        if hasattr(s, "trans_start"):
            out.append((int(s.trans_start), float(s.action_start - s.trans_start)))
        else:
            start, trans = s
            out.append((int(start), float(trans)))
    if not out:
        if T:
            raise ValueError(f"finish: {T} frames but no steps")
        return out
    if out[0][0] != 0:
        raise ValueError(f"finish: the first step starts at frame {out[0][0]}, expected 0")
    for k, (start, trans) in enumerate(out):
        end = out[k + 1][0] if k + 1 < len(out) else T
        if not end > start:
            raise ValueError(f"finish: step {k} spans frames [{start}, {end}) of {T}")
        if not (math.isfinite(trans) and trans >= 0):
            raise ValueError(f"finish: step {k} has transition length {trans}")
    return out


def _quats(f: np.ndarray) -> np.ndarray:
    """The 52 rotation slots of a frame as unit quaternions (52, 4)."""
    return matrix_to_quat_v(rot6d_to_matrix(f[:312].reshape(52, 6)))


def _continuous(tail, first: np.ndarray, rest: np.ndarray, ratio: float) -> bool:
    """True when the seam is already continuous: each raw frame s .. s+K (`first`, (K+1, 315)) moves the
    joints (mean over the 52) at most `ratio` (SEAM_CONTINUOUS_RATIO) times the step s-2 -> s-1 of the shown
    motion (tail (2, 315), seamed). False without two frames before (tail None)."""
    if tail is None:
        return False
    _, p = forward_kinematics(np.concatenate([tail, first]), rest)  # (K+3, 52, 3)
    move = np.linalg.norm(p[1:] - p[:-1], axis=-1).sum(-1) / 52  # (K+2,) mean joint move per frame step
    return bool(np.all(move[1:] <= ratio * move[0]))


def _seam_params(prev2, prev1, anchor, nxt, k: int, n: int):
    """Per channel (52 rotation slots, then the translation): (u, decay, target velocity); and the span."""
    qa, qb = _quats(prev1), _quats(anchor)
    w_src = quat_to_axis_angle_v(quat_mul_v(qa, quat_conj_v(_quats(prev2)))) if prev2 is not None else np.zeros((52, 3))
    w_tgt = quat_to_axis_angle_v(quat_mul_v(_quats(nxt), quat_conj_v(qb))) if nxt is not None else np.zeros((52, 3))
    qt = quat_mul_v(axis_angle_to_quat_v(-k * w_tgt), qb)  # target at s: the anchor moved back k frames
    qd = quat_mul_v(axis_angle_to_quat_v(0.5 * (w_src + w_tgt)), qa)  # source: s-1 moved on by the mean velocity
    r = quat_to_axis_angle_v(quat_mul_v(qd, quat_conj_v(qt)))
    chans = [_offset(r[c], w_src[c] - w_tgt[c], n, w_tgt[c]) for c in range(52)]
    vs = prev1[312:315] - prev2[312:315] if prev2 is not None else np.zeros(3)
    vt = nxt[312:315] - anchor[312:315] if nxt is not None else np.zeros(3)
    r = prev1[312:315] + 0.5 * (vs + vt) - (anchor[312:315] - k * vt)
    chans.append(_offset(r, vs - vt, n, vt))
    return chans, max(float(k), *(c[1][3] for c in chans))


def _offset(r, dv, n, vel):
    r = np.asarray(r, dtype=np.float64)
    x0 = math.sqrt(float(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]))
    if x0 > 1e-9:
        u = r / x0
        return u, write_decay(x0, float(dv[0] * u[0] + dv[1] * u[1] + dv[2] * u[2]), n), np.asarray(vel, dtype=np.float64)
    return np.zeros(3), write_decay(0.0, 0.0, n), np.asarray(vel, dtype=np.float64)


def _apply_seam(chans, i: int, k: int, anchor: np.ndarray, f: np.ndarray) -> None:
    """Frame s + i in place: for i < k the anchor moved back, then the offsets (channels at 0 untouched)."""
    back = k - i if i < k else 0
    x = np.array([decay_at(c[1], i) for c in chans[:52]])
    idx = np.nonzero((x != 0) | (back > 0))[0]
    if len(idx):
        u = np.stack([chans[c][0] for c in idx])
        if back > 0:
            vel = np.stack([chans[c][2] for c in idx])
            R = axis_angle_to_matrix_v(-back * vel) @ rot6d_to_matrix(anchor[:312].reshape(52, 6)[idx])
        else:
            R = rot6d_to_matrix(f[:312].reshape(52, 6)[idx])
        out = axis_angle_to_matrix_v(u * x[idx, None]) @ R
        rows = f[:312].reshape(52, 6)
        rows[idx] = out[:, :2].reshape(-1, 6)
    u, d, vel = chans[52]
    xt = decay_at(d, i)
    if back > 0:
        f[312:315] = anchor[312:315] - back * vel + u * xt
    elif xt != 0:
        f[312:315] += u * xt


def _foot_speeds(F: np.ndarray, before, fps: float) -> np.ndarray:
    """Horizontal speeds (n, 4) of the foot joints F (n, 4, 3); before: (4, 3) of the frame before, or None.
    Central differences; one-sided where a neighbour is missing (contacts.footSpeeds)."""
    n = len(F)
    xy = F[:, :, :2]
    prev = np.empty_like(xy)
    prev[1:] = xy[:-1]
    has_prev = np.ones(n, bool)
    if before is None:
        has_prev[0] = False
        prev[0] = xy[0]
    else:
        prev[0] = before[:, :2]
    has_next = np.arange(n) < n - 1
    nxt = np.empty_like(xy)
    nxt[:-1] = xy[1:]
    nxt[-1] = xy[-1]
    d = np.zeros_like(xy)
    c = has_prev & has_next
    d[c] = (nxt[c] - prev[c]) / 2
    b = has_prev & ~has_next
    d[b] = xy[b] - prev[b]
    f = ~has_prev & has_next
    d[f] = nxt[f] - xy[f]
    return np.hypot(d[..., 0], d[..., 1]) * fps


def _ground(F, V, sole, prior: float) -> tuple[float, int]:
    h = F[:, :, 2] - sole  # (n, 4) sole heights
    planted = ((h - prior < CONTACT_ON_HEIGHT) & (V < CONTACT_ON_SPEED)).any(axis=1)
    if not planted.any():
        return prior, 0
    return float(np.median(h[planted].min(axis=1))), int(planted.sum())


def _leg_reach(P: np.ndarray, side: int, px: float, py: float, tz: float) -> tuple[float, float, float, float]:
    """(dx, dy, dz, c): the pinned ankle (px, py, tz) relative to the hip, and c = |d|^2 - r^2 with
    r = LOCK_REACH x (hip-knee + knee-ankle); c > 0: out of reach (contacts.outOfReach)."""
    hip, knee, ankle = P[1 + side], P[4 + side], P[7 + side]
    r = LOCK_REACH * (math.dist(hip.tolist(), knee.tolist()) + math.dist(knee.tolist(), ankle.tolist()))
    dx, dy, dz = px - float(hip[0]), py - float(hip[1]), tz - float(hip[2])
    return dx, dy, dz, dx * dx + dy * dy + dz * dz - r * r


def _reach(b: list, P: np.ndarray, side: int, tz: float) -> None:
    """Pulls the pin (b[2], b[3]) toward the generated ankle P[7 + side] (horizontally) until the pinned
    ankle (at height tz) is within LOCK_REACH of the leg's length from the hip (contacts.reachPin):
    an unreachable pin would straighten the leg and lift the foot off the floor."""
    ankle = P[7 + side]
    dx, dy, _, c = _leg_reach(P, side, b[2], b[3], tz)
    if c <= 0:
        return
    ex, ey = float(ankle[0]) - b[2], float(ankle[1]) - b[3]
    a = ex * ex + ey * ey
    hb = dx * ex + dy * ey  # half of the linear coefficient
    disc = hb * hb - a * c
    lam = 1.0 if not (a > 1e-12 and disc >= 0) else min(1.0, max(0.0, (-hb - math.sqrt(disc)) / a))
    b[2], b[3] = b[2] + lam * ex, b[3] + lam * ey


def _smooth(w: float) -> float:
    return w * w * (3 - 2 * w)


def _step_target(b: list, ax: float, ay: float, tzs: float) -> tuple[float, float, float]:
    """One frame of a foot's step (b[4] frames left, from (b[5], b[6])): the ankle target, and at the
    step's last frame the foot is planted again under the generated ankle (contacts.stepTarget)."""
    b[4] -= 1
    u = 1.0 - b[4] / STEP_FRAMES  # 1/STEP_FRAMES .. 1
    su = _smooth(u)
    tx, ty = b[5] + su * (ax - b[5]), b[6] + su * (ay - b[6])
    tz = tzs + STEP_LIFT * math.sin(math.pi * u) if b[4] > 0 else tzs
    if b[4] == 0:
        b[0], b[1], b[2], b[3] = 1.0, 1.0, ax, ay
    return tx, ty, tz


def finish_motion(frames: np.ndarray, rest_joints: np.ndarray, sole_y: float, steps: Sequence, *, seams: bool = True,
                  ground: bool = True, feet: bool = True, fps: float = FPS,
                  continuous_ratio: float = SEAM_CONTINUOUS_RATIO) -> tuple[np.ndarray, list[dict]]:
    """Finishes a generated motion (the twin of src/core/finish/finishMotion.ts).

    frames: (T, 315) raw world frames (DESIGN §1 layout; 20 fps).
    rest_joints: (52, 3) rest joints of the body the motion is shown on (body frame, Y up), e.g. the
        body asset's; sole_y: that body's soles (lowest rest vertex y). `finish_body(body)` gives both.
    steps: one entry per generated step, in order: (start frame, transition length), or an object
        with `trans_start` and `action_start` (evaluation.rollout.StepSpan); step k spans
        [start_k, start_k+1), the last one to T; the first starts at 0 (ACTOR's: transition 0).
    seams / ground / feet: the three stages (all on: the page's default).
    continuous_ratio: SEAM_CONTINUOUS_RATIO, the page's; another value only to measure the rule
        (python -m export seam-sweep).
    Returns (finished frames (T, 315) float32, one report per step: {"step", "seam_cm",
    "ground_lift_cm", "planted_frames", "foot_lock_cm", "locked_frames", "foot_steps"}).
    """
    raw = np.asarray(frames, dtype=np.float32).reshape(-1, 315)
    T = len(raw)
    spans = _steps(steps, T)
    rest = np.asarray(rest_joints, dtype=np.float32).reshape(52, 3).astype(np.float64)  # as the body stores them
    sole = rest[list(FOOT_JOINTS), 1] - float(sole_y)
    out = np.zeros((T, 315), np.float32)
    st = {"has": False}
    reports = []
    for k, (s, trans) in enumerate(spans):
        e = spans[k + 1][0] if k + 1 < len(spans) else T
        n = e - s
        W = raw[s:e].astype(np.float64)
        rep = {"step": k, "seam_cm": 0.0, "ground_lift_cm": 0.0, "planted_frames": 0, "foot_lock_cm": 0.0, "locked_frames": 0,
               "foot_steps": 0}
        N = seam_frames(trans, n)
        has = st["has"]
        # 1. seams
        if seams and has and not _continuous(st["tail"] if st["tail_n"] == 2 else None, W[:settle_frames(n) + 1], rest,
                                     continuous_ratio):
            K = settle_frames(n)
            chans, span = _seam_params(st["tail"][0] if st["tail_n"] == 2 else None, st["tail"][1], W[K],
                                       W[K + 1] if K + 1 < n else None, K, N)
            anchor = W[K].copy()
            for i in range(min(n, math.ceil(span))):
                _apply_seam(chans, i, K, anchor, W[i])
            _, pa = forward_kinematics(raw[s:s + 1], rest)
            _, pb = forward_kinematics(W[:1], rest)
            rep["seam_cm"] = float(np.max(np.linalg.norm(pa[0] - pb[0], axis=-1)) * 100)
        if n >= 2:
            tail, tail_n = W[n - 2:n].copy(), 2
        else:
            tail = np.stack([st["tail"][1] if has else np.zeros(315), W[0]])
            tail_n = 2 if has else 1
        # foot joints of the seamed frames, speeds
        _, Ps = forward_kinematics(W, rest, LEG_JOINTS)
        F = Ps[:, list(FOOT_JOINTS)]
        V = _foot_speeds(F, st["feet"] if has else None, fps)
        # 2. ground
        prior = st["ground"] if has else 0.0
        g = 0.0
        if ground:
            g, rep["planted_frames"] = _ground(F, V, sole, prior)
        target = -g
        if ground and has:
            x0 = st["lift"] - target
            sign = -1.0 if x0 < 0 else 1.0
            d = write_decay(abs(x0), st["lift_v"] * sign, N)
            L = np.array([target + sign * decay_at(d, i) for i in range(n)])
        else:
            L = np.full(n, target)
        if ground:
            W[:, 314] += L
        lift_v = L[-1] - L[-2] if n >= 2 else (L[-1] - st["lift"] if has else 0.0)
        rep["ground_lift_cm"] = float(L[-1] * 100)
        # 3. feet
        # per foot: contact, weight, pin x, pin y, step frames left, step start x, y
        foot = [list(x) for x in st["foot"]] if has else [[0.0] * 7, [0.0] * 7]
        if feet:
            G, P = forward_kinematics(W, rest, LEG_JOINTS)  # lifted, before any IK (IK on frame i leaves i+1 alone)
            for i in range(n):
                locked = False
                for side in (0, 1):
                    b = foot[side]
                    ax, ay, az = (float(v) for v in P[i, 7 + side])
                    tzs = max(az, sole[side])  # the ankle's height with its sole on z = 0 (or above)
                    if b[4] > 0:  # stepping: from the old pin toward the generated ankle, lifted
                        tx, ty, tz = _step_target(b, ax, ay, tzs)
                        rep["foot_lock_cm"] = max(rep["foot_lock_cm"], 100 * math.sqrt((tx - ax) ** 2 + (ty - ay) ** 2 + (tz - az) ** 2))
                        solve_leg_ik(W[i], side, G[i], P[i], (tx, ty, tz))
                        continue
                    prev = b[0] == 1
                    h, v = az - sole[side], V[i, side]
                    c = (h < CONTACT_OFF_HEIGHT and v < CONTACT_OFF_SPEED) if prev else (h < CONTACT_ON_HEIGHT and v < CONTACT_ON_SPEED)
                    if c and prev:
                        dist = math.hypot(b[2] - ax, b[3] - ay)
                        if dist > LOCK_LEASH:
                            b[2] = ax + (LOCK_LEASH / dist) * (b[2] - ax)
                            b[3] = ay + (LOCK_LEASH / dist) * (b[3] - ay)
                    w = b[1]
                    if c and not prev:
                        sw = _smooth(w)
                        b[2], b[3] = ax + sw * (b[2] - ax), ay + sw * (b[3] - ay)
                    w = min(1.0, w + 1 / FOOT_BLEND_IN) if c else max(0.0, w - 1 / FOOT_BLEND_OUT)
                    b[0], b[1] = (1.0 if c else 0.0), w
                    if STEP_FRAMES > 0 and c and w >= 1 and foot[1 - side][4] == 0 and _leg_reach(P[i], side, b[2], b[3], tzs)[3] > 0:
                        b[4], b[5], b[6] = STEP_FRAMES, b[2], b[3]  # out of reach: a step starts on this frame
                        tx, ty, tz = _step_target(b, ax, ay, tzs)
                        rep["foot_lock_cm"] = max(rep["foot_lock_cm"], 100 * math.sqrt((tx - ax) ** 2 + (ty - ay) ** 2 + (tz - az) ** 2))
                        solve_leg_ik(W[i], side, G[i], P[i], (tx, ty, tz))
                        rep["foot_steps"] += 1
                        continue
                    if w > 0:
                        _reach(b, P[i], side, tzs)
                        sw = _smooth(w)
                        tx, ty = ax + sw * (b[2] - ax), ay + sw * (b[3] - ay)
                        tz = az + sw * (tzs - az)
                        rep["foot_lock_cm"] = max(rep["foot_lock_cm"], 100 * math.sqrt((tx - ax) ** 2 + (ty - ay) ** 2 + (tz - az) ** 2))
                        solve_leg_ik(W[i], side, G[i], P[i], (tx, ty, tz))
                        locked = locked or c
                if locked:
                    rep["locked_frames"] += 1
        st = {"has": True, "tail": tail, "tail_n": tail_n, "ground": g if ground else 0.0, "lift": float(L[-1]),
              "lift_v": float(lift_v), "feet": F[-1].copy(), "foot": foot}
        out[s:e] = W.astype(np.float32)
        reports.append(rep)
    return out, reports


def steps_of(trans_lens: Sequence[int], action_lens: Sequence[int]) -> list[tuple[int, int]]:
    """(start, transition length) of steps laid out [T_0, S_0, T_1, S_1, ...] (multiact.assemble)."""
    out, start = [], 0
    for t, a in zip(trans_lens, action_lens):
        out.append((start, int(t)))
        start += int(t) + int(a)
    return out
