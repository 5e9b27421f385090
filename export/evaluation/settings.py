"""What one evaluation run does: its settings (repetitions, sample sizes, time budget), the methods
it compares, the budget rule that stops repeating a section, and the capped per-label sampling every
section draws its windows with (export/evaluation/evaluate.py, long_term.py, variants.py).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

MACVAE_METHODS = ("macvae", "macvae_zero_canon", "macvae_prevnet_all", "macvae_shared_latent")
INTERP_METHODS = ("actor_interp", "actor_interp_aligned")
LONG_TERM_METHODS = ("macvae", "macvae_zero_canon", "actor_interp", "actor_interp_aligned")


@dataclass
class Settings:
    reps: int = 10
    cap_per_label: int = 40  # windows per label in each generated / reference sample
    long_steps: int = 20
    long_sequences: int = 32
    seed: int = 0
    jerk_context: int = 10  # frames before/after the transition start in the jerk curve plot
    budget_minutes: float = 14.0  # > 0: stop repeating (after >= 2 repetitions) when a section would overrun
    quick: bool = False


QUICK = Settings(reps=2, cap_per_label=6, long_steps=4, long_sequences=6, budget_minutes=0.0, quick=True)


def out_of_time(settings: Settings, r: int, started: float, share: float, run_start: float | None = None) -> bool:
    """True when another repetition of a section that began at `started` (r + 1 done) would end after
    run_start + share * budget (run_start defaults to started)."""
    if settings.budget_minutes <= 0 or r + 1 < 2:
        return False
    per = (time.time() - started) / (r + 1)
    base = started if run_start is None else run_start
    return time.time() + per > base + share * settings.budget_minutes * 60


def capped(labels: np.ndarray, cap: int, rng: np.random.Generator, eligible: np.ndarray | None = None) -> np.ndarray:
    """Random indices, at most `cap` per label (the official test_per_label sampling)."""
    idx = np.flatnonzero(eligible) if eligible is not None else np.arange(len(labels))
    idx = rng.permutation(idx)
    out, count = [], {}
    for i in idx:
        c = int(labels[i])
        if count.get(c, 0) < cap:
            count[c] = count.get(c, 0) + 1
            out.append(i)
    return np.sort(np.array(out, np.int64))
