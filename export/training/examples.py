"""Canonical training examples of MACVAE and ACTOR, from the corpus or synthetic.

MACVAE: every [S_p, T, S_c] window, canonicalized whole with anchor = the last frame of S_p (face-front
or zero, as the model config's canon); frames after the window's end are zero. ACTOR: single-action
segments (centre crop to the window, plus start and end crops of long ones), face-front canonicalized
about their first frame with its height kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from ..geometry import canonicalize as canon_mod
from ..geometry.frame import pack
from ..geometry.rotations import axis_angle_to_matrix

Tensor = torch.Tensor


@dataclass
class Data:
    """Canonical training examples. MACVAE: frames (N, W, 315) windows [S_p, T, S_c, 0...];
    ACTOR: frames (N, W, 315) single-action segments, trans_len = prev_len = prev_action = 0."""
    frames: Tensor
    prev_len: Tensor
    trans_len: Tensor
    curr_len: Tensor
    prev_action: Tensor
    action: Tensor
    style: Tensor

    def __len__(self) -> int:
        return self.frames.shape[0]

    def take(self, idx: Tensor) -> "Data":
        return Data(*(getattr(self, k)[idx] for k in self.__dataclass_fields__))


def _zero_tail(frames: Tensor, length: Tensor) -> Tensor:
    t = torch.arange(frames.shape[1])[None, :, None]
    return frames * (t < length[:, None, None]).to(frames.dtype)


def canonical_windows(frames: Tensor, prev_len: Tensor, total_len: Tensor, canon: str) -> Tensor:
    """World windows (N, W, 315) -> canonical about frame prev_len-1; frames from total_len on = 0."""
    fn = {"face_front": canon_mod.face_front, "zero": canon_mod.zero}.get(canon)
    if fn is None:
        raise ValueError(f"examples.canonical_windows: canon must be 'face_front' or 'zero', got {canon!r}")
    return _zero_tail(fn(frames, prev_len - 1).frames.float(), total_len)


def canonical_segments(frames: Tensor, length: Tensor) -> Tensor:
    """ACTOR's canonical start: face-front about frame 0, then its height added back."""
    c = canon_mod.face_front(frames, torch.zeros(frames.shape[0], dtype=torch.long))
    out = c.frames.clone()
    out[..., 314] += c.origin[:, None, 2]
    return _zero_tail(out.float(), length)


def synthetic(kind: str, n: int, n_labels: int, seed: int = 0, window: int = 120) -> Data:
    """Smooth synthetic motions (label-specific joint oscillations and root drift), world frames
    already canonical; for tests and for developing without the corpus."""
    g = torch.Generator().manual_seed(seed)
    t = torch.arange(window, dtype=torch.float32)

    def segment(label: Tensor, phase: Tensor) -> Tensor:  # (n,) -> (n, W, 52, 3) axis-angle, (n, W, 3)
        freq = 0.05 + 0.04 * label.float()
        amp = 0.3 + 0.1 * (label.float() % 3)
        joint = torch.arange(52, dtype=torch.float32)
        ang = amp[:, None, None] * torch.sin(freq[:, None, None] * t[None, :, None] + phase[:, None, None]
                                             + 0.3 * joint[None, None, :])
        aa = torch.zeros(label.shape[0], window, 52, 3)
        aa[..., 0] = ang
        aa[:, :, 0, 0] = math.pi / 2  # upright, facing -Y
        trans = torch.zeros(label.shape[0], window, 3)
        trans[..., 1] = -0.02 * (label.float() % 2)[:, None] * t
        trans[..., 2] = 0.9
        return aa, trans

    a = torch.randint(0, n_labels, (n,), generator=g)
    phase = torch.rand(n, generator=g) * 6.28
    aa, tr = segment(a, phase)
    frames = pack(axis_angle_to_matrix(aa), tr)  # (n, W, 315)
    if kind == "actor":
        length = torch.randint(20, window + 1, (n,), generator=g)
        zeros = torch.zeros(n, dtype=torch.long)
        return Data(canonical_segments(frames, length), zeros, zeros, length, zeros, a, zeros)
    pa = (a + 1 + torch.randint(0, n_labels - 1, (n,), generator=g)) % n_labels
    lp = torch.randint(10, 50, (n,), generator=g)
    lt = torch.randint(2, 6, (n,), generator=g)
    lc = torch.randint(20, 60, (n,), generator=g)
    aa_p, _ = segment(pa, phase)
    f_idx = t[None, :, None, None]
    w_blend = ((f_idx - lp[:, None, None, None]) / lt[:, None, None, None].float()).clamp(0, 1)
    mixed = pack(axis_angle_to_matrix(aa_p * (1 - w_blend) + aa * w_blend), tr)
    total = lp + lt + lc
    return Data(canonical_windows(mixed, lp, total, "face_front"), lp, lt, lc, pa, a,
                torch.zeros(n, dtype=torch.long))


ACTOR_MIN_LEN = 20  # frames: shorter single-action segments are not used for ACTOR


def _stack(motions: list[np.ndarray], window: int) -> Tensor:
    out = np.zeros((len(motions), window, 315), dtype=np.float32)
    for i, m in enumerate(motions):
        out[i, :len(m)] = m
    return torch.from_numpy(out)


def corpus_data(corpus, kind: str, split: str, canon: str = "face_front", mirrored: bool | None = None,
                window: int = 120) -> Data:
    """Canonical examples of one split of an export.data.corpus_data Corpus (docs/corpus_format.md).

    macvae: every [S_p, T, S_c] window. actor: every single-action segment of >= ACTOR_MIN_LEN frames,
    cropped to the window at its centre, plus start and end crops of segments longer than 1.5 windows."""
    if kind == "macvae":
        ws = [corpus.window(i) for i in corpus.window_indices(split, mirrored)]
        if not ws:
            raise ValueError(f"examples.corpus_data: no {split} windows (mirrored={mirrored})")
        lp, lt, lc = (torch.tensor([getattr(w, k) for w in ws]) for k in ("len_p", "len_t", "len_c"))
        frames = canonical_windows(_stack([w.motion for w in ws], window), lp, lp + lt + lc, canon)
        return Data(frames, lp, lt, lc, torch.tensor([w.label_p for w in ws]),
                    torch.tensor([w.label_c for w in ws]), torch.tensor([w.style for w in ws]))
    if kind != "actor":
        raise ValueError(f"examples.corpus_data: kind must be 'macvae' or 'actor', got {kind!r}")
    samples = []
    for i in corpus.segment_indices(split, mirrored, min_len=ACTOR_MIN_LEN):
        crops = ["center"] + (["start", "end"] if corpus.segments[i]["length"] > 1.5 * window else [])
        samples += [corpus.segment(i, window, crop) for crop in crops]
    if not samples:
        raise ValueError(f"examples.corpus_data: no {split} segments (mirrored={mirrored})")
    length = torch.tensor([len(s.motion) for s in samples])
    zeros = torch.zeros(len(samples), dtype=torch.long)
    return Data(canonical_segments(_stack([s.motion for s in samples], window), length), zeros, zeros, length,
                zeros, torch.tensor([s.label for s in samples]), torch.tensor([s.style for s in samples]))
