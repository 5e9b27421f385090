"""Rest phases of a gesture sequence, found from the motion itself, labelled `stand`.

Rule (measured on our retargeted body at 20 fps, world metres), on one continuous sequence (a clip, or
clips joined at seamless junctions):
- speed_t = the largest, over the 22 body joints (0..21), of the joint's world speed
  |p_{t+1} - p_{t-1}| fps / 2, then a centred moving average over SMOOTH frames. The largest (not the
  mean) so a one-handed wave counts as motion.
- A frame is at rest when speed_t < REST_SPEED, both wrists hang low (wrist z below pelvis z +
  HANDS_DOWN) and the trunk is upright (pelvis -> neck within UPRIGHT_DEG of vertical): a hand held up
  at the top of a raise, or a held bow, is slow but is not standing at rest.
- Rest phases are the runs of rest frames at least MIN_REST long, anywhere in the sequence (in dataset 2
  the clips are cut mid-motion, so the rests between repetitions lie inside the clips). The frames
  between rest phases carry the content label; an action run shorter than MIN_ACTION between two rests
  (a fidget) joins the rest around it.
- Only gestures done standing (not locomotion) may have rest phases: a walk that slows at the edge of
  the capture volume is not `stand`. A sequence with no action run keeps its content label.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REST_SPEED = 0.25  # m/s, fastest joint
SMOOTH = 5  # frames
MIN_REST = 10  # frames (0.5 s at 20 fps)
HANDS_DOWN = 0.15  # m: wrists below pelvis height + this
UPRIGHT_DEG = 25.0  # trunk tilt from vertical
PELVIS, NECK, LEFT_WRIST, RIGHT_WRIST = 0, 12, 20, 21
MIN_ACTION = 10  # frames
STAND = "stand"
LOCOMOTION = frozenset({"walk", "run", "dash", "walk-back", "walk-left", "walk-right",
                        "walk-turn-left", "walk-turn-right"})


@dataclass(frozen=True)
class Segment:
    start: int
    end: int  # exclusive
    label: str

    @property
    def length(self) -> int:
        return self.end - self.start

    def as_dict(self) -> dict:
        return {"start": self.start, "end": self.end, "label": self.label}


def joint_speed(positions: np.ndarray, fps: float, smooth: int = SMOOTH) -> np.ndarray:
    """Positions (F, J, 3) -> smoothed speed of the fastest joint (F,), m/s."""
    if positions.ndim != 3 or positions.shape[-1] != 3:
        raise ValueError(f"phases: positions must be (F, J, 3), got {positions.shape}")
    f = positions.shape[0]
    if f < 2:
        return np.zeros(f)
    v = np.linalg.norm(np.gradient(positions, axis=0), axis=-1).max(1) * fps  # (F, J) -> (F,)
    if smooth > 1 and f >= smooth:
        k = np.ones(smooth) / smooth
        pad = smooth // 2
        v = np.convolve(np.pad(v, pad, mode="edge"), k, mode="valid")
    return v


def hands_down(positions: np.ndarray) -> np.ndarray:
    """(F, J>=22, 3) world positions -> (F,) both wrists below pelvis height + HANDS_DOWN."""
    top = positions[:, PELVIS, 2] + HANDS_DOWN
    return (positions[:, LEFT_WRIST, 2] < top) & (positions[:, RIGHT_WRIST, 2] < top)


def upright(positions: np.ndarray) -> np.ndarray:
    """(F, J>=22, 3) -> (F,) trunk (pelvis -> neck) within UPRIGHT_DEG of world up."""
    d = positions[:, NECK] - positions[:, PELVIS]
    cos = d[:, 2] / np.maximum(np.linalg.norm(d, axis=-1), 1e-9)
    return cos > np.cos(np.deg2rad(UPRIGHT_DEG))


def rest_mask(positions: np.ndarray, fps: float) -> np.ndarray:
    """(F, J>=22, 3) world positions -> (F,) frames at rest (slow, hands down, upright)."""
    return (joint_speed(positions[:, :22], fps) < REST_SPEED) & hands_down(positions) & upright(positions)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) runs of True."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def segments_from_rest(rest: np.ndarray, label: str, min_rest: int = MIN_REST,
                       min_action: int = MIN_ACTION) -> list[Segment]:
    """Segments of a sequence from its per-frame rest mask (F,)."""
    f = len(rest)
    if f <= 0:
        raise ValueError("phases: empty sequence")
    rest = rest.copy()
    for a, b in _runs(rest):
        if b - a < min_rest:
            rest[a:b] = False
    for a, b in _runs(~rest):
        if b - a < min_action and a > 0 and b < f:
            rest[a:b] = True  # a fidget between two rests
    if rest.all() or not (~rest).any():
        return [Segment(0, f, label)]
    out = [Segment(a, b, STAND) for a, b in _runs(rest)] + [Segment(a, b, label) for a, b in _runs(~rest)]
    return sorted(out, key=lambda s: s.start)


def sequence_segments(positions: np.ndarray, fps: float, label: str) -> list[Segment]:
    """Segments of one continuous sequence: rest phases as `stand`, the rest the content label."""
    if positions.ndim != 3 or positions.shape[1] < 22:
        raise ValueError(f"phases: positions must be (F, >=22, 3), got {positions.shape}")
    if label in LOCOMOTION:
        return [Segment(0, positions.shape[0], label)]
    return segments_from_rest(rest_mask(positions, fps), label)


def split_at_junctions(segments: list[Segment], junctions: list[int], min_len: int = MIN_ACTION) -> list[Segment]:
    """Cut action segments at clip junctions (each clip of a take is one repetition of its action), where
    both parts keep at least min_len frames. `stand` segments are not cut."""
    out: list[Segment] = []
    for s in segments:
        cuts = [j for j in sorted(junctions) if s.start < j < s.end] if s.label != STAND else []
        a = s.start
        for j in cuts:
            if j - a >= min_len and s.end - j >= min_len:
                out.append(Segment(a, j, s.label))
                a = j
        out.append(Segment(a, s.end, s.label))
    return out
