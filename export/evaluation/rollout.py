"""The MultiAct recurrent loop in Python (DESIGN §5): long-term motion from a sequence of labels.

Step 1 comes from ACTOR. Each later step takes the previous ACTION motion (its last frames, as many as
fit in the window beside the new transition and action), canonicalizes it with anchor = its last frame
(face-front, or zero for the ablation), runs MACVAE with the next label and fresh noise, uncanonicalizes
[T, S_c] with the same C and origin and appends it.

Models are used through their `generate` methods (export/models): macvae.generate(prev, prev_len,
trans_len, curr_len, action, style, z_p, z_c) -> (B, W, 315) and actor.generate(action, style, length, z)
-> (B, W, 315); the latent sizes come from `model.config.latent`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from ..geometry import canonicalize as canon_mod

Tensor = torch.Tensor


@dataclass
class StepSpan:
    """Frames of one step inside a long motion: transition [trans_start, action_start), action
    [action_start, end). Step 1 has no transition (trans_start == action_start == 0)."""
    label: int
    trans_start: int
    action_start: int
    end: int


@dataclass
class LongMotion:
    frames: np.ndarray  # (N, 315) world frames
    steps: list[StepSpan] = field(default_factory=list)

    def action(self, k: int) -> np.ndarray:
        s = self.steps[k]
        return self.frames[s.action_start:s.end]

    def transition(self, k: int) -> np.ndarray:
        s = self.steps[k]
        return self.frames[s.trans_start:s.action_start]


def _ids(x, b: int, name: str, fn: str) -> Tensor:
    t = torch.as_tensor(x, dtype=torch.long).reshape(-1)
    if t.numel() == 1 and b != 1:
        t = t.expand(b)
    if t.shape != (b,):
        raise ValueError(f"rollout.{fn}: {name} must have {b} entries, got shape {tuple(t.shape)}")
    return t.contiguous()


def _canonicalizer(canon: str):
    if canon == "face_front":
        return canon_mod.face_front
    if canon == "zero":
        return canon_mod.zero
    raise ValueError(f"rollout: canon must be 'face_front' or 'zero', got {canon!r}")


def macvae_step(macvae, prev_actions: list[np.ndarray | Tensor], action, trans_len, curr_len, style,
                generator: torch.Generator, canon: str | None = None) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """One MACVAE step for a batch of B previous action motions (each (L_b, 315), world frames).

    Returns (transitions, actions): lists of B world-frame arrays (trans_len[b], 315), (curr_len[b], 315).
    """
    cfg = macvae.config
    w = cfg.window
    b = len(prev_actions)
    if b == 0:
        raise ValueError("rollout.macvae_step: no previous motions")
    action, style = _ids(action, b, "action", "macvae_step"), _ids(style, b, "style", "macvae_step")
    trans_len, curr_len = _ids(trans_len, b, "trans_len", "macvae_step"), _ids(curr_len, b, "curr_len", "macvae_step")
    if int((trans_len + curr_len).max()) >= w or int(curr_len.min()) < 1 or int(trans_len.min()) < 0:
        raise ValueError(f"rollout.macvae_step: need trans_len >= 0, curr_len >= 1 and trans_len+curr_len < {w}, "
                         f"got {trans_len.tolist()}, {curr_len.tolist()}")
    room = w - trans_len - curr_len  # (B,) frames of S_p that fit beside [T, S_c]
    prev = torch.zeros(b, w, 315)
    prev_len = torch.zeros(b, dtype=torch.long)
    for i, p in enumerate(prev_actions):
        p = torch.as_tensor(np.asarray(p) if not torch.is_tensor(p) else p, dtype=torch.float32)
        if p.ndim != 2 or p.shape[1] != 315 or p.shape[0] < 1:
            raise ValueError(f"rollout.macvae_step: previous motion {i} must be (L>=1, 315), got {tuple(p.shape)}")
        n = min(p.shape[0], int(room[i]))
        prev[i, :n] = p[-n:]  # left-aligned: the last n frames of the previous action
        prev_len[i] = n
    canon = cfg.canon if canon is None else canon
    c = _canonicalizer(canon)(prev, prev_len - 1)  # anchor = last valid frame of each prev
    valid = (torch.arange(w)[None, :] < prev_len[:, None])[..., None]  # (B, W, 1)
    prev_c = torch.where(valid, c.frames, torch.zeros(()))  # padding stays exactly zero
    z_p = torch.randn(b, cfg.latent, generator=generator)
    z_c = torch.randn(b, cfg.latent, generator=generator)
    with torch.no_grad():
        out = macvae.generate(prev_c, prev_len, trans_len, curr_len, action, style, z_p, z_c)  # (B, W, 315)
    world = canon_mod.uncanonicalize(out, c.C, c.origin).numpy()
    trans, acts = [], []
    for i in range(b):
        lt, lc = int(trans_len[i]), int(curr_len[i])
        trans.append(world[i, :lt].copy())
        acts.append(world[i, lt:lt + lc].copy())
    return trans, acts


def actor_step(actor, action, length, style, generator: torch.Generator) -> list[np.ndarray]:
    """ACTOR single-action motions: list of B arrays (length[b], 315) in ACTOR's own frame."""
    b = int(torch.as_tensor(action).numel())
    action, style = _ids(action, b, "action", "actor_step"), _ids(style, b, "style", "actor_step")
    length = _ids(length, b, "length", "actor_step")
    w = actor.config.window
    if int(length.min()) < 1 or int(length.max()) > w:
        raise ValueError(f"rollout.actor_step: lengths must lie in [1, {w}], got {length.tolist()}")
    z = torch.randn(b, actor.config.latent, generator=generator)
    with torch.no_grad():
        out = actor.generate(action, style, length, z).numpy()  # (B, W, 315)
    return [out[i, :int(length[i])].copy() for i in range(b)]


def multiact(actor, macvae, labels: np.ndarray, trans_len: np.ndarray, action_len: np.ndarray,
             generator: torch.Generator, style=0, canon: str | None = None) -> list[LongMotion]:
    """Long-term motion for B label sequences: labels (B, S) ids; trans_len/action_len indexed by label
    (C,) give each step's lengths. Returns B LongMotion with S steps each."""
    labels = np.asarray(labels, dtype=np.int64)
    if labels.ndim != 2 or labels.shape[1] < 1:
        raise ValueError(f"rollout.multiact: labels must be (B, S>=1), got shape {labels.shape}")
    trans_len, action_len = np.asarray(trans_len, np.int64), np.asarray(action_len, np.int64)
    if labels.min() < 0 or labels.max() >= min(len(trans_len), len(action_len)):
        raise ValueError(f"rollout.multiact: label ids {labels.min()}..{labels.max()} outside the length tables "
                         f"({len(trans_len)}, {len(action_len)})")
    b, s = labels.shape
    style = _ids(style, b, "style", "multiact")
    first = actor_step(actor, labels[:, 0], action_len[labels[:, 0]], style, generator)
    parts = [[f] for f in first]
    spans = [[StepSpan(int(labels[i, 0]), 0, 0, len(first[i]))] for i in range(b)]
    last_action = first
    for k in range(1, s):
        lab = labels[:, k]
        trans, acts = macvae_step(macvae, last_action, lab, trans_len[lab], action_len[lab], style, generator, canon)
        for i in range(b):
            start = spans[i][-1].end
            parts[i] += [trans[i], acts[i]]
            spans[i].append(StepSpan(int(lab[i]), start, start + len(trans[i]), start + len(trans[i]) + len(acts[i])))
        last_action = acts
    return [LongMotion(np.concatenate(parts[i]).astype(np.float32), spans[i]) for i in range(b)]


def style_ids(model, style: np.ndarray) -> np.ndarray:
    """Style ids for a model: the corpus ids if it is style-conditioned, else 0."""
    return style if getattr(model.config, "use_style", False) else np.zeros_like(style)
