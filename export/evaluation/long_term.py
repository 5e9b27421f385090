"""The long-term section of the evaluation: recurrent steps over random walks of the TEST-split label
pairs; per step recognizer top-1 of the step's action, transition FID against real test transitions,
foot height and penetration. MACVAE face-front and zero-canonicalized, and the ACTOR + interpolation
baselines (unaligned and aligned)."""

from __future__ import annotations

import time

import numpy as np

from . import baselines, metrics
from .rollout import multiact, style_ids
from .settings import INTERP_METHODS, LONG_TERM_METHODS, capped, out_of_time


def label_walks(pairs: np.ndarray, n: int, steps: int, rng: np.random.Generator) -> np.ndarray:
    """(n, steps) label sequences: random walks over the (prev, next) pairs seen in the test split."""
    succ: dict[int, list[int]] = {}
    for a, b in pairs:
        succ.setdefault(int(a), []).append(int(b))
    succ = {a: sorted(set(v)) for a, v in succ.items()}
    if not succ:
        raise ValueError("long_term.label_walks: no label pairs")
    starts = sorted(succ)
    out = np.zeros((n, steps), np.int64)
    for i in range(n):
        cur = int(rng.choice(starts))
        out[i, 0] = cur
        for k in range(1, steps):
            nxt = succ.get(cur)
            cur = int(rng.choice(nxt)) if nxt else int(rng.choice(starts))  # dead end: restart
            out[i, k] = cur
    return out



def long_term(data, rec, models, settings, rng, gen, real, log, run_start: float | None = None) -> dict:
    test_w = data.windows["test"]
    actor = models.get("actor")
    if actor is None:
        return {}
    pairs = np.stack([test_w.prev_action, test_w.action], 1)
    tl, al = data.mean_lengths("test")
    methods = [m for m in LONG_TERM_METHODS if m in models or m in INTERP_METHODS]
    steps = settings.long_steps
    vals: dict[str, np.ndarray] = {}
    t_sec = time.time()
    for r in range(settings.reps):
        tr = time.time()
        labels = label_walks(pairs, settings.long_sequences, steps, rng)
        ref = capped(test_w.action, settings.cap_per_label, rng, test_w.trans_len > 0)
        pos = {int(k): n for n, k in enumerate(real["test"]["t_index"])}
        ft_ref = real["test"]["t_feats"][[pos[i] for i in ref]]
        style = rng.choice(test_w.style, size=settings.long_sequences)  # one style per sequence
        for name in methods:
            if name in INTERP_METHODS:
                seqs = baselines.interp_rollout(actor, labels, tl, al, gen, aligned=name == "actor_interp_aligned",
                                                style=style_ids(actor, style))
            else:
                if getattr(models[name].config, "use_style", False) != getattr(actor.config, "use_style", False):
                    raise ValueError(f"evaluate: {name} and actor disagree on use_style")
                seqs = multiact(actor, models[name], labels, tl, al, gen, style=style_ids(actor, style))
            for k in range(steps):
                acts = [m.action(k) for m in seqs]
                lg, _, (h, p) = rec.with_foot(acts)
                row = {"top1": metrics.topk_accuracy(lg, labels[:, k], 1), "foot_height": h, "penetration": p,
                       "transition_fid": np.nan}
                if k > 0:
                    trans = [m.transition(k) for m in seqs if len(m.transition(k))]
                    if len(trans) >= 2:
                        _, tf = rec(trans)
                        row["transition_fid"] = metrics.fid(tf, ft_ref)
                for key, v in row.items():
                    vals.setdefault(f"long_term.{name}.{key}", np.full((settings.reps, steps), np.nan))[r, k] = v
        log(f"evaluate: repetition {r + 1}/{settings.reps} long-term in {time.time() - tr:.0f}s")
        if out_of_time(settings, r, t_sec, 0.95 if run_start is not None else 0.45, run_start):
            log(f"evaluate: time budget: long-term stops after {r + 1} repetitions")
            break
    done = r + 1
    out: dict = {"_long_reps": done}
    for key, v in vals.items():
        v = v[:done]
        out[key] = [None if np.isnan(v[:, k]).any() else metrics.mean_interval(v[:, k]) for k in range(steps)]
    return out
