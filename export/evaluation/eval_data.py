"""Evaluation data: the real windows and action segments of each split, and joint positions of any
motion by forward kinematics of our body (the 22 body joints).

`EvalData` is what the recognizer training and `python -m export evaluate` read; `load_eval_data` builds
it from the corpus cache (export/data/corpus_data.py, docs/corpus_format.md). Tests build it directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..geometry import kinematics
from ..geometry import rotations as rot
from ..paths import BODY
from .recognizer import BODY_JOINTS, SegmentSet

DEFAULT_BODY = BODY
FOOT_JOINTS = (7, 8, 10, 11)  # left/right ankle, left/right foot (ball)


@dataclass
class Windows:
    """Real [S_p, T, S_c] windows (N, W, 315), frames [0, l_p+l_t+l_c) valid, in any one rigid frame."""
    frames: np.ndarray
    prev_len: np.ndarray
    trans_len: np.ndarray
    curr_len: np.ndarray
    prev_action: np.ndarray
    action: np.ndarray
    style: np.ndarray
    boundary: np.ndarray | None = None  # (N,) id of the distinct boundary (crops share it); default: own id
    seen_v1: np.ndarray | None = None  # (N,) bool: its block was in the first (block) split's train

    def __post_init__(self) -> None:
        n = self.frames.shape[0]
        if self.frames.ndim != 3 or self.frames.shape[2] != 315:
            raise ValueError(f"eval_data.Windows: frames must be (N, W, 315), got {self.frames.shape}")
        if self.boundary is None:
            self.boundary = np.arange(n, dtype=np.int64)
        if self.seen_v1 is None:
            self.seen_v1 = np.zeros(n, bool)
        for name in ("prev_len", "trans_len", "curr_len", "prev_action", "action", "style", "boundary", "seen_v1"):
            v = getattr(self, name)
            if np.shape(v) != (n,):
                raise ValueError(f"eval_data.Windows: {name} must have shape ({n},), got {np.shape(v)}")
        total = self.prev_len + self.trans_len + self.curr_len
        if n and (total.max() > self.frames.shape[1] or self.prev_len.min() < 1 or self.curr_len.min() < 1):
            raise ValueError("eval_data.Windows: lengths must satisfy l_p >= 1, l_c >= 1, l_p+l_t+l_c <= W")

    def __len__(self) -> int:
        return int(self.frames.shape[0])

    def subset(self, idx: np.ndarray) -> "Windows":
        return Windows(*(getattr(self, k)[idx] for k in ("frames", "prev_len", "trans_len", "curr_len",
                                                         "prev_action", "action", "style", "boundary", "seen_v1")))

    def one_per_boundary(self, rng: np.random.Generator) -> np.ndarray:
        """Sorted window indices, one random crop of each distinct boundary."""
        order = rng.permutation(len(self))
        _, first = np.unique(self.boundary[order], return_index=True)
        return np.sort(order[first])

    def part(self, i: int, which: str) -> np.ndarray:
        lp, lt, lc = int(self.prev_len[i]), int(self.trans_len[i]), int(self.curr_len[i])
        sl = {"prev": slice(0, lp), "trans": slice(lp, lp + lt), "curr": slice(lp + lt, lp + lt + lc),
              "all": slice(0, lp + lt + lc)}[which]
        return self.frames[i, sl]


@dataclass
class EvalData:
    labels: list[str]
    rest_joints: np.ndarray  # (52, 3) body frame
    parents: list[int]
    windows: dict[str, Windows]  # split -> real windows (never mirrored)
    # (split, mirrored) -> list of (L_i, 315) motions, or a callable returning an iterable of them
    segment_frames: dict[tuple[str, bool], object] = field(default_factory=dict)
    segment_labels: dict[tuple[str, bool], np.ndarray] = field(default_factory=dict)
    segment_styles: dict[tuple[str, bool], np.ndarray] = field(default_factory=dict)
    source: str = ""
    # split -> real sequences [(frames (L, 315), junction frames)], for in-clip references
    sequences: dict[str, list[tuple[np.ndarray, list[int]]]] = field(default_factory=dict)

    def joints(self, motions: list[np.ndarray], max_len: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """FK of a list of (L_i, 315) motions -> padded body joints (N, T, 22, 3) float32 and lengths (N,).
        With max_len, each motion keeps its first max_len frames."""
        lengths = np.array([min(len(m), max_len or len(m)) for m in motions], np.int64)
        if len(motions) == 0:
            return np.zeros((0, 1, BODY_JOINTS, 3), np.float32), lengths
        if lengths.min() < 1:
            raise ValueError("eval_data.joints: a motion has no frames")
        t = int(lengths.max())
        pad = np.zeros((len(motions), t, 315), np.float32)
        pad[..., 0] = 1.0  # identity 6D for padding frames keeps FK finite
        pad[..., 4] = 1.0
        for i, m in enumerate(motions):
            pad[i, :lengths[i]] = m[:lengths[i]]
        out = np.zeros((len(motions), t, BODY_JOINTS, 3), np.float32)
        rest = torch.from_numpy(np.asarray(self.rest_joints, np.float32)[:BODY_JOINTS])
        par = list(self.parents[:BODY_JOINTS])
        for s in range(0, len(motions), 512):
            x = torch.from_numpy(pad[s:s + 512])
            # only the 22 body joints' rotations: 6D of joints 0..21 are the first 22*6 values
            d6 = x[..., :BODY_JOINTS * 6].reshape(x.shape[:-1] + (BODY_JOINTS, 6))  # (b, T, 132) -> (b, T, 22, 6)
            _, p = kinematics.forward_kinematics(rest, par, rot.rot6d_to_matrix(d6), x[..., 312:315])
            out[s:s + 512] = p.numpy()
        for i, n in enumerate(lengths):
            out[i, n:] = 0.0
        return out, lengths

    def joints_each(self, motions: list[np.ndarray]) -> list[np.ndarray]:
        """FK of a list of (L_i, 315) motions -> a list of their (L_i, 22, 3) body joints (joints, unpadded)."""
        j, n = self.joints(motions)
        return [j[i, :int(n[i])] for i in range(len(motions))]

    def segments(self, split: str, mirrored: bool = False, max_len: int | None = None) -> SegmentSet:
        """Action segments of a split as joints; mirrored=True adds the mirrored copies (training only)."""
        keys = [(split, False)] + ([(split, True)] if mirrored else [])
        joints, labels = [], []
        for k in keys:
            if k not in self.segment_frames:
                if k[1]:
                    continue
                raise KeyError(f"eval_data.segments: no {split!r} segments (have {sorted(self.segment_frames)})")
            src = self.segment_frames[k]
            chunk: list[np.ndarray] = []
            for m in list(src() if callable(src) else src) + [None]:  # FK in chunks: joints only are kept
                if m is not None:
                    chunk.append(m)
                if chunk and (m is None or len(chunk) == 256):
                    j, ln = self.joints(chunk, max_len)
                    joints += [j[i, :ln[i]] for i in range(len(chunk))]
                    chunk = []
            labels.append(np.asarray(self.segment_labels[k], np.int64))
        lab = np.concatenate(labels) if labels else np.zeros(0, np.int64)
        if len(joints) != len(lab):
            raise ValueError(f"eval_data.segments: {len(joints)} {split} segments but {len(lab)} labels")
        t = max((len(j) for j in joints), default=1)
        pad = np.zeros((len(joints), t, BODY_JOINTS, 3), np.float32)
        for i, j in enumerate(joints):
            pad[i, :len(j)] = j
        return SegmentSet(pad, np.array([len(j) for j in joints], np.int64), lab)

    def mean_lengths(self, split: str = "test") -> tuple[np.ndarray, np.ndarray]:
        """Per-label mean transition and action length over a split's windows (labels as S_c);
        labels never seen as S_c get the overall means (the official code keeps such stats in stats.pkl)."""
        w = self.windows[split]
        c = len(self.labels)
        tl, al = np.zeros(c, np.int64), np.zeros(c, np.int64)
        for k in range(c):
            m = w.action == k
            tl[k] = round(float(w.trans_len[m].mean())) if m.any() else round(float(w.trans_len.mean()))
            al[k] = round(float(w.curr_len[m].mean())) if m.any() else round(float(w.curr_len.mean()))
        return tl, np.maximum(al, 1)


SEGMENT_MAX = 160  # frames kept of a long segment (centre crop); recognizer crops of <= 120 lie inside


def load_eval_data(corpus: str | Path | None = None, body: str | Path | None = None,
                   segment_max: int = SEGMENT_MAX) -> EvalData:
    """Build EvalData from the corpus cache (export.data.corpus_data) and the body asset. Windows: real
    clips only (mirrored copies are never evaluated); segments: real and mirrored, loaded lazily."""
    from ..body import asset as bodyasset
    from ..data import corpus_data

    b = bodyasset.load_body(body or DEFAULT_BODY)
    c = corpus_data.load_corpus(corpus) if corpus else corpus_data.load_corpus()
    info_sha = c.info.get("body", {}).get("sha256")
    windows = {}
    for split in corpus_data.SPLITS:
        idx = c.window_indices(split, mirrored=False)
        n = len(idx)
        frames = np.zeros((n, 120, 315), np.float32)
        cols = {k: np.zeros(n, np.int64) for k in ("prev_len", "trans_len", "curr_len", "prev_action", "action", "style")}
        keys = []
        for k, i in enumerate(idx):
            w = c.window(i)
            frames[k, :len(w.motion)] = w.motion
            for name, v in (("prev_len", w.len_p), ("trans_len", w.len_t), ("curr_len", w.len_c),
                            ("prev_action", w.label_p), ("action", w.label_c), ("style", w.style)):
                cols[name][k] = v
            keys.append((c.windows[i]["seq"], c.windows[i]["start"] + w.len_p))  # one key per boundary
        boundary = np.unique(np.array(keys, np.int64).reshape(-1, 2), axis=0, return_inverse=True)[1].reshape(-1)
        seen = np.array([c.sequences[c.windows[i]["seq"]].get("split_v1") == "train" for i in idx], bool)
        windows[split] = Windows(frames, **cols, boundary=boundary.astype(np.int64), seen_v1=seen.reshape(n))
    seg_frames, seg_labels, seg_styles = {}, {}, {}
    for split in corpus_data.SPLITS:
        for mirrored in (False, True):
            idx = c.segment_indices(split, mirrored=mirrored)
            seg_frames[(split, mirrored)] = (lambda idx=idx: (c.segment(i, segment_max).motion for i in idx))
            seg_labels[(split, mirrored)] = np.array([c.label_id(c.segments[i]["label"]) for i in idx], np.int64)
            seg_styles[(split, mirrored)] = np.array([c.style_id(c.segments[i]["style"]) for i in idx], np.int64)
    source = f"{c.path} (body sha256 {info_sha})"
    sequences = {"test": [(np.array(c.sequence_motion(s["id"]), np.float32), [j["frame"] for j in s["junctions"]])
                          for s in c.sequences if s["split"] == "test" and not s["mirrored"]]}
    return EvalData(list(c.labels), np.asarray(b.rest_joints, np.float32), list(b.parents), windows,
                    seg_frames, seg_labels, seg_styles, source, sequences)
