"""Load the corpus cache written by `python -m export corpus` (format: docs/corpus_format.md).

    from export.data.corpus_data import load_corpus
    c = load_corpus()                       # export/.cache/corpus
    for w in c.iter_windows("train"):       # [S_p, T, S_c] windows
        w.motion                            # (L, 315) float32, L = len_p + len_t + len_c <= 120
        w.len_p, w.len_t, w.len_c, w.label_p, w.label_c, w.style   # ints (ids into c.labels / c.styles)
    for s in c.iter_segments("train", max_len=120):   # single-action segments
        s.motion, s.label, s.style
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

import numpy as np

from ..paths import CORPUS

DEFAULT_PATH = CORPUS
SPLITS = ("train", "val", "test")
FRAME_DIM = 315


class CorpusError(ValueError):
    pass


@dataclass
class WindowSample:
    index: int
    motion: np.ndarray  # (L, 315) float32
    len_p: int
    len_t: int
    len_c: int
    label_p: int
    label_c: int
    style: int
    gap_root_cm: float
    mirrored: bool


@dataclass
class SegmentSample:
    index: int
    motion: np.ndarray  # (L, 315) float32
    label: int
    style: int
    mirrored: bool


@dataclass
class Corpus:
    path: Path
    motion: np.ndarray  # (F_total, 315) float32, memory-mapped
    sequences: list[dict]
    windows: list[dict]
    segments: list[dict]
    labels: list[str]
    styles: list[str]
    info: dict

    def label_id(self, name: str) -> int:
        try:
            return self.labels.index(name)
        except ValueError:
            raise CorpusError(f"corpus_data: unknown label {name!r}; labels are {self.labels}") from None

    def style_id(self, name: str) -> int:
        try:
            return self.styles.index(name)
        except ValueError:
            raise CorpusError(f"corpus_data: unknown style {name!r}; styles are {self.styles}") from None

    def sequence_motion(self, seq: int) -> np.ndarray:
        s = self.sequences[seq]
        return self.motion[s["start"]: s["start"] + s["length"]]

    def window(self, i: int) -> WindowSample:
        w = self.windows[i]
        length = w["len_p"] + w["len_t"] + w["len_c"]
        m = self.sequence_motion(w["seq"])[w["start"]: w["start"] + length]
        return WindowSample(i, np.array(m, dtype=np.float32), w["len_p"], w["len_t"], w["len_c"],
                            self.label_id(w["label_p"]), self.label_id(w["label_c"]), self.style_id(w["style"]),
                            float(w["gap_root_cm"]), bool(w["mirrored"]))

    def segment(self, i: int, max_len: int | None = None, crop: str = "center") -> SegmentSample:
        """Single-action segment i; longer than max_len -> cropped (crop: start | center | end)."""
        s = self.segments[i]
        start, length = s["start"], s["length"]
        if max_len is not None and length > max_len:
            off = {"start": 0, "center": (length - max_len) // 2, "end": length - max_len}.get(crop)
            if off is None:
                raise CorpusError(f"corpus_data: crop must be start, center or end, got {crop!r}")
            start, length = start + off, max_len
        m = self.sequence_motion(s["seq"])[start: start + length]
        return SegmentSample(i, np.array(m, dtype=np.float32), self.label_id(s["label"]),
                             self.style_id(s["style"]), bool(s["mirrored"]))

    def _select(self, rows: list[dict], split: str | None, mirrored: bool | None) -> list[int]:
        if split is not None and split not in SPLITS:
            raise CorpusError(f"corpus_data: split must be one of {SPLITS}, got {split!r}")
        return [i for i, r in enumerate(rows)
                if (split is None or r["split"] == split) and (mirrored is None or r["mirrored"] == mirrored)]

    def window_indices(self, split: str | None = None, mirrored: bool | None = None,
                       max_gap_cm: float | None = None, kind: str | None = None) -> list[int]:
        """kind: None (all), "phase" (label changes) or "junction" (next repetition of the same action)."""
        if kind not in (None, "phase", "junction"):
            raise CorpusError(f"corpus_data: window kind must be phase or junction, got {kind!r}")
        idx = self._select(self.windows, split, mirrored)
        if kind is not None:
            idx = [i for i in idx if self.windows[i]["kind"] == kind]
        if max_gap_cm is not None:
            idx = [i for i in idx if self.windows[i]["gap_root_cm"] <= max_gap_cm
                   and self.windows[i]["gap_pose_cm"] <= max_gap_cm]
        return idx

    def iter_windows(self, split: str | None = None, mirrored: bool | None = None,
                     max_gap_cm: float | None = None, kind: str | None = None) -> Iterator[WindowSample]:
        for i in self.window_indices(split, mirrored, max_gap_cm, kind):
            yield self.window(i)

    def segment_indices(self, split: str | None = None, mirrored: bool | None = None,
                        min_len: int = 1, label: str | None = None) -> list[int]:
        idx = self._select(self.segments, split, mirrored)
        return [i for i in idx if self.segments[i]["length"] >= min_len
                and (label is None or self.segments[i]["label"] == label)]

    def iter_segments(self, split: str | None = None, mirrored: bool | None = None, min_len: int = 1,
                      max_len: int | None = None, label: str | None = None,
                      crop: str = "center") -> Iterator[SegmentSample]:
        for i in self.segment_indices(split, mirrored, min_len, label):
            yield self.segment(i, max_len, crop)

    def pairs(self, split: str | None = "train", mirrored: bool | None = None) -> dict[tuple[str, str], int]:
        """(previous label, next label) -> window count."""
        out: dict[tuple[str, str], int] = {}
        for i in self.window_indices(split, mirrored):
            k = (self.windows[i]["label_p"], self.windows[i]["label_c"])
            out[k] = out.get(k, 0) + 1
        return dict(sorted(out.items()))


def _read_json(path: Path):
    if not path.exists():
        raise CorpusError(f"corpus_data: missing {path} (build it with `python -m export corpus`)")
    return json.loads(path.read_text())


def load_corpus(path: str | Path = DEFAULT_PATH, mmap: bool = True) -> Corpus:
    """Read a corpus folder; motion.npy is memory-mapped unless mmap=False."""
    p = Path(path)
    if not (p / "motion.npy").exists():
        raise CorpusError(f"corpus_data: no motion.npy in {p} (build it with `python -m export corpus`)")
    motion = np.load(p / "motion.npy", mmap_mode="r" if mmap else None)
    if motion.ndim != 2 or motion.shape[1] != FRAME_DIM or motion.dtype != np.float32:
        raise CorpusError(f"corpus_data: {p / 'motion.npy'} must be float32 (F, 315), got {motion.dtype} {motion.shape}")
    labels = _read_json(p / "labels.json")
    c = Corpus(p, motion, _read_json(p / "sequences.json"), _read_json(p / "windows.json"),
               _read_json(p / "segments.json"), labels["labels"], labels["styles"], _read_json(p / "build_info.json"))
    for s in c.sequences:
        if s["start"] < 0 or s["start"] + s["length"] > motion.shape[0]:
            raise CorpusError(f"corpus_data: sequence {s['id']} [{s['start']}, +{s['length']}) outside motion.npy "
                              f"({motion.shape[0]} frames)")
    return c
