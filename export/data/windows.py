"""Training windows [S_p, T, S_c] around real label boundaries, and single-action segments.

Transition rule (official MultiAct sampling, at 20 fps): around the boundary b between a previous
segment of length n_p and a current one of length n_c, T = [b - t_p, b + t_c) with
t_p = min(5, floor(0.1 n_p)) and t_c = min(5, floor(0.1 n_c)). S_p ends where T starts, S_c starts
where T ends.

Crops (a window is at most MAX_LEN frames): let a_p = n_p - t_p and a_c = n_c - t_c frames be
available and B = MAX_LEN - t_p - t_c. If a_p + a_c <= B the window takes everything. Otherwise the
candidate S_p lengths are: (1) max(MIN_PREV, B - a_c) (all of S_c that fits), and B/4, B/2, 3B/4; each
is clipped to [MIN_PREV, a_p], S_c takes min(a_c, B - l_p), and duplicates are dropped. S_p keeps the
frames next to T (its start is cropped), S_c keeps the frames next to T (its end is cropped).
A boundary yields no window when a_p < MIN_PREV or a_c < MIN_CURR.

Boundaries are label changes (kind "phase") and, in joined takes, clip junctions between two
repetitions of the same action (kind "junction", label_p == label_c). BABEL's annotated transition
segments give windows of kind "transition" (transition_windows: T is the annotated segment).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

from .phases import Segment

MAX_LEN = 120
MAX_TRANSITION = 5
TRANSITION_FRACTION = 0.1
MIN_PREV = 4  # PrevNet reads the last 4 frames of S_p
MIN_CURR = 4


@dataclass(frozen=True)
class Window:
    start: int  # first frame of S_p, in its sequence
    len_p: int
    len_t: int
    len_c: int
    label_p: str
    label_c: str
    boundary: int  # frame of the label change, in its sequence
    kind: str = "phase"  # "phase" (label change) or "junction" (next repetition, same label)

    @property
    def length(self) -> int:
        return self.len_p + self.len_t + self.len_c

    def as_dict(self) -> dict:
        return asdict(self)


def transition_lengths(n_p: int, n_c: int) -> tuple[int, int]:
    if n_p <= 0 or n_c <= 0:
        raise ValueError(f"windows: segment lengths must be positive, got {n_p}, {n_c}")
    return (min(MAX_TRANSITION, int(TRANSITION_FRACTION * n_p)),
            min(MAX_TRANSITION, int(TRANSITION_FRACTION * n_c)))


def boundary_windows(prev: Segment, curr: Segment, max_len: int = MAX_LEN, junction: bool = False) -> list[Window]:
    """All crops of the window around the boundary prev | curr (adjacent segments); a boundary between
    two segments of one label must be a clip junction (junction=True)."""
    if prev.end != curr.start:
        raise ValueError(f"windows: segments not adjacent: {prev} then {curr}")
    if prev.label == curr.label and not junction:
        raise ValueError(f"windows: no boundary between two {prev.label!r} segments (not a junction)")
    t_p, t_c = transition_lengths(prev.length, curr.length)
    a_p, a_c = prev.length - t_p, curr.length - t_c
    if a_p < MIN_PREV or a_c < MIN_CURR:
        return []
    b = prev.end
    kind = "junction" if prev.label == curr.label else "phase"
    return [Window(b - t_p - lp, lp, t_p + t_c, lc, prev.label, curr.label, b, kind)
            for lp, lc in crop_choices(a_p, a_c, max_len - t_p - t_c)]


def crop_choices(a_p: int, a_c: int, budget: int) -> list[tuple[int, int]]:
    """(len_p, len_c) crops of a_p / a_c available frames beside a transition, within budget frames."""
    if a_p + a_c <= budget:
        return [(a_p, a_c)]
    cands = [max(MIN_PREV, budget - a_c), budget // 4, budget // 2, (3 * budget) // 4]
    choices: list[tuple[int, int]] = []
    for lp in cands:
        lp = max(MIN_PREV, min(a_p, lp))
        lc = min(a_c, budget - lp)
        if lc >= MIN_CURR and (lp, lc) not in choices:
            choices.append((lp, lc))
    return choices


def transition_windows(prev: Segment, trans: Segment, curr: Segment, max_len: int = MAX_LEN) -> list[Window]:
    """All crops of the window around an ANNOTATED transition segment (BABEL): prev | trans | curr
    adjacent. T is the transition segment widened by the official margins, t_p = min(5, 0.1 n_p) frames
    of prev and t_c = min(5, 0.1 n_c) of curr (the official BABEL loader widens it so; it computes both
    margins from n_p, here each side uses its own length). No window when T leaves no room for
    MIN_PREV + MIN_CURR frames or a side has too few frames (kind "transition", boundary = trans.start)."""
    if prev.end != trans.start or trans.end != curr.start:
        raise ValueError(f"windows: segments not adjacent: {prev}, {trans}, {curr}")
    t_p, t_c = transition_lengths(prev.length, curr.length)
    a_p, a_c = prev.length - t_p, curr.length - t_c
    len_t = t_p + trans.length + t_c
    if a_p < MIN_PREV or a_c < MIN_CURR or max_len - len_t < MIN_PREV + MIN_CURR:
        return []
    b = trans.start
    return [Window(b - t_p - lp, lp, len_t, lc, prev.label, curr.label, b, "transition")
            for lp, lc in crop_choices(a_p, a_c, max_len - len_t)]


def sequence_windows(segments: list[Segment], max_len: int = MAX_LEN,
                     junctions: list[int] | tuple = ()) -> list[Window]:
    """Windows around every boundary of one continuous sequence's segments (junctions: clip junction
    frames, where two segments of the same label may meet)."""
    out: list[Window] = []
    for prev, curr in zip(segments, segments[1:]):
        out.extend(boundary_windows(prev, curr, max_len, junction=prev.end in junctions))
    return out
