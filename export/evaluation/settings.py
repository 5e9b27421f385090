"""What one evaluation run does: its settings (repetitions, long-term size, time budget), the budget
rule that stops repeating a section, and the capped per-label sampling (variants.py draws with it).
The methods it compares are in methods.py; the sections in boundaries.py, label_fidelity.py,
long_term.py.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np


@dataclass
class Settings:
    reps: int = 10
    long_steps: int = 20
    long_sequences: int = 32
    seed: int = 0
    budget_minutes: float = 12.0  # > 0: a section stops repeating (after 2) when it would overrun its share
    quick: bool = False


QUICK = Settings(reps=2, long_steps=4, long_sequences=6, budget_minutes=0.0, quick=True)
SHARES = {"boundaries": 0.35, "labels": 0.55, "long_term": 0.97}  # cumulative shares of the budget


def out_of_time(budget_s: float, run_start: float, r: int, section_start: float, share: float) -> bool:
    """True when, after r + 1 >= 2 repetitions of a section begun at section_start, one more would end
    after run_start + share * budget_s (budget_s <= 0: never)."""
    if budget_s <= 0 or r + 1 < 2:
        return False
    per = (time.time() - section_start) / (r + 1)
    return time.time() + per > run_start + share * budget_s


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
