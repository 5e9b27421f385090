"""Rest phases at the start and end of a clip, found from the motion itself, labelled `stand`.

Rule (measured on our retargeted body at 20 fps, world metres):
- speed_t = the largest, over the 22 body joints (0..21), of the joint's world speed
  |p_{t+1} - p_{t-1}| fps / 2, then a centred moving average over SMOOTH frames. The largest (not the
  mean) so a one-handed wave counts as motion.
- A clip starts at rest if its first frames have speed below REST_SPEED; the rest phase runs until the
  first frame at or above it. Likewise backwards from the end.
- A rest phase counts only if it lasts at least MIN_REST frames and leaves an action of at least
  MIN_ACTION frames; otherwise the clip has no rest phase on that side.
- Only clips whose content is a gesture done standing (not locomotion) may have rest phases: a walk
  that slows at the edge of the capture volume is not `stand`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REST_SPEED = 0.25  # m/s, fastest joint
SMOOTH = 5  # frames
MIN_REST = 10  # frames (0.5 s at 20 fps)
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


def rest_lengths(speed: np.ndarray, threshold: float = REST_SPEED, min_rest: int = MIN_REST,
                 min_action: int = MIN_ACTION) -> tuple[int, int]:
    """Frames of rest at the start and at the end of a clip (0 where none)."""
    f = len(speed)
    moving = np.flatnonzero(speed >= threshold)
    if len(moving) == 0:
        return 0, 0  # never moves: no action to bound
    head = int(moving[0])
    tail = int(f - 1 - moving[-1])
    if head < min_rest:
        head = 0
    if tail < min_rest:
        tail = 0
    if f - head - tail < min_action:
        return 0, 0
    return head, tail


def label_segments(num_frames: int, label: str, head: int, tail: int) -> list[Segment]:
    """[stand][label][stand] segments of a clip given its rest lengths."""
    if num_frames <= 0:
        raise ValueError(f"phases: clip has {num_frames} frames")
    if head < 0 or tail < 0 or head + tail >= num_frames:
        raise ValueError(f"phases: bad rest lengths head={head} tail={tail} for {num_frames} frames")
    out = []
    if head:
        out.append(Segment(0, head, STAND))
    out.append(Segment(head, num_frames - tail, label))
    if tail:
        out.append(Segment(num_frames - tail, num_frames, STAND))
    return out


def clip_segments(positions: np.ndarray, fps: float, label: str) -> list[Segment]:
    """Segments of one clip: rest phases as `stand` around the content label (none for locomotion)."""
    if label in LOCOMOTION:
        return [Segment(0, positions.shape[0], label)]
    head, tail = rest_lengths(joint_speed(positions, fps))
    return label_segments(positions.shape[0], label, head, tail)


def merge_segments(segments: list[Segment]) -> list[Segment]:
    """Join touching segments with the same label (e.g. the stand at a junction of two clips)."""
    out: list[Segment] = []
    for s in segments:
        if out and out[-1].label == s.label and out[-1].end == s.start:
            out[-1] = Segment(out[-1].start, s.end, s.label)
        else:
            if out and s.start != out[-1].end:
                raise ValueError(f"phases: segments not contiguous at {out[-1].end} / {s.start}")
            out.append(s)
    return out
