"""Read BABEL's release JSON (train.json, val.json) and the user's BABEL label map.

A release file is {babel_sid: row}; a row has `feat_p` (the AMASS npz, relative to the AMASS root,
e.g. "CMU/CMU/86/86_05_poses.npz"), `dur` (s), `seq_ann` {labels: [...]} (labels of the whole
sequence) and `frame_ann` ({labels: [...]} or null). A label has `proc_label` (the processed label, the
key of the label map), `raw_label`, `act_cat` (list of action categories), `seg_id` and, in
frame_ann, `start_t` / `end_t` (s). As the official loader (data/datasets/BABEL.py): the label of a
segment is its `proc_label`; a row without frame_ann gets its seq_ann labels over the whole sequence;
segments with start == end are dropped; a segment whose proc_label is "transition" is a transition.

The label ids come from the user's MultiAct_RELEASE `data/datautils/babel_label.py`, read the way
the official converter reads it (export/official/babel.py: parsed, never executed).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..official.babel import TRANSITION, ReleaseError, read_label_file

SPLITS = ("train", "val")


class BabelError(ValueError):
    """A BABEL release file or row that cannot be read."""


class LabelOutsideMap(BabelError):
    """A segment's proc_label is not a key of the babel_label.py label map."""


@dataclass(frozen=True)
class BabelLabel:
    proc_label: str
    start_t: float | None   # None for a seq_ann label (the whole sequence)
    end_t: float | None
    act_cat: tuple[str, ...] = ()
    seg_id: str = ""

    @property
    def is_transition(self) -> bool:
        return self.proc_label == TRANSITION


@dataclass(frozen=True)
class BabelSequence:
    sid: str
    feat_p: str
    dur: float
    split: str
    labels: tuple[BabelLabel, ...]
    frame_level: bool  # True: frame_ann labels with times; False: seq_ann labels over the whole motion
    extra: dict = field(default_factory=dict)


@dataclass(frozen=True)
class LabelMap:
    ids: dict[str, int]          # every BABEL proc_label -> official id (embedding row)
    over_twenty: tuple[str, ...]  # label_over_twenty, file order
    source: str

    def check(self, name: str, where: str) -> int:
        if name not in self.ids:
            raise LabelOutsideMap(f"babel: label {name!r} of {where} is not in the label map {self.source}")
        return self.ids[name]


def read_label_map(path: str | Path) -> LabelMap:
    """The label map and label_over_twenty of a babel_label.py file, or of a MultiAct_RELEASE root."""
    p = Path(path)
    if p.is_dir():
        p = p / "data" / "datautils" / "babel_label.py"
    try:
        ids, used = read_label_file(p)
    except ReleaseError as e:
        raise BabelError(str(e)) from e
    return LabelMap(dict(ids), tuple(used), str(p))


def _label(raw: dict, where: str, timed: bool) -> BabelLabel:
    if not isinstance(raw, dict) or not isinstance(raw.get("proc_label"), str):
        raise BabelError(f"babel: {where} has no string proc_label: {str(raw)[:80]}")
    cat = raw.get("act_cat") or []
    if isinstance(cat, str):
        cat = [cat]
    start = end = None
    if timed:
        try:
            start, end = float(raw["start_t"]), float(raw["end_t"])
        except (KeyError, TypeError, ValueError) as e:
            raise BabelError(f"babel: {where} ({raw.get('proc_label')!r}) lacks numeric start_t / end_t: {e}") from e
        if end < start:
            raise BabelError(f"babel: {where} ({raw['proc_label']!r}) ends before it starts: {start} > {end}")
    return BabelLabel(raw["proc_label"], start, end, tuple(str(c) for c in cat), str(raw.get("seg_id", "")))


def parse_release(obj: object, split: str, where: str = "<json>") -> list[BabelSequence]:
    """The rows of one release file (already JSON-decoded), in file order."""
    if split not in SPLITS:
        raise BabelError(f"babel: split must be one of {SPLITS}, got {split!r}")
    if not isinstance(obj, dict):
        raise BabelError(f"babel: {where} must hold an object {{babel_sid: row}}, got {type(obj).__name__}")
    out = []
    for sid, row in obj.items():
        w = f"{where}[{sid}]"
        if not isinstance(row, dict) or not isinstance(row.get("feat_p"), str):
            raise BabelError(f"babel: {w} has no feat_p path")
        frame_ann = row.get("frame_ann")
        ann = frame_ann if frame_ann is not None else row.get("seq_ann")
        if not isinstance(ann, dict) or not isinstance(ann.get("labels"), list):
            raise BabelError(f"babel: {w} has neither frame_ann nor seq_ann labels")
        labels = tuple(_label(raw, f"{w}.{'frame_ann' if frame_ann is not None else 'seq_ann'}.labels[{i}]",
                              frame_ann is not None) for i, raw in enumerate(ann["labels"]))
        try:
            dur = float(row.get("dur", 0.0))
        except (TypeError, ValueError):
            raise BabelError(f"babel: {w} dur {row.get('dur')!r} is not a number") from None
        out.append(BabelSequence(str(sid), row["feat_p"], dur, split, labels, frame_ann is not None))
    return out


def read_release(folder: str | Path, split: str) -> list[BabelSequence]:
    """<folder>/<split>.json (BABEL's release layout, e.g. babel_v1.0_release/train.json)."""
    path = Path(folder) / f"{split}.json"
    if not path.is_file():
        raise BabelError(f"babel: release file {path} not found")
    try:
        obj = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise BabelError(f"babel: cannot read {path} as JSON: {e}") from e
    return parse_release(obj, split, str(path))
