"""FID that can fail (issue #14): disjoint, de-duplicated references and a real-vs-real noise floor.

Protocol per repetition, over the DISTINCT boundaries (or segments) of the test split:
- `halves`: a random split of the sample ids into two disjoint halves A and B.
- Generated motion is conditioned on half A only; its FID is taken against real half B (never a real
  sample that shares a boundary with a generated one). The floor is FID(real A, real B): two disjoint
  real samples of the same size. Over repetitions both become [mean, low, high] triples.
- `verdict`: a FID whose mean lies at or below the floor's upper bound is "within noise" (it cannot
  be told from real test motion with this sample); a difference between two methods is "within noise"
  when it is smaller than the floor's mean or their intervals overlap.
- `small_sample_note`: Fréchet distances over D-dimensional features need many more than D samples; a
  sample smaller than 10 x D is flagged beside the figure.
"""

from __future__ import annotations

import numpy as np

from . import metrics

MIN_SAMPLES_PER_DIM = 10


def halves(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Two disjoint random halves (sorted indices) of range(n); the first gets the extra one."""
    if n < 4:
        raise ValueError(f"fid_protocol.halves: need at least 4 distinct samples for two halves, got {n}")
    p = rng.permutation(n)
    k = (n + 1) // 2
    return np.sort(p[:k]), np.sort(p[k:])


def fid_and_floor(generated: np.ndarray, real_a: np.ndarray, real_b: np.ndarray) -> tuple[float, float]:
    """(FID(generated on A, real B), floor FID(real A, real B)); features (N, D)."""
    return metrics.fid(generated, real_b), metrics.fid(real_a, real_b)


def verdict(value: list[float] | None, floor: list[float] | None) -> str:
    """'within noise' when value's mean <= floor's upper bound, else 'above the floor'."""
    if value is None or floor is None:
        return "n/a"
    return "within noise" if value[0] <= floor[2] else "above the floor"


def difference_verdict(a: list[float] | None, b: list[float] | None, floor: list[float] | None) -> str:
    """How two methods' FIDs compare: 'within noise' if |a - b| < the floor's mean or their intervals
    overlap, else whether a is 'lower' or 'higher'."""
    if a is None or b is None or floor is None:
        return "n/a"
    if abs(a[0] - b[0]) < floor[0] or (a[1] <= b[2] and b[1] <= a[2]):
        return "within noise"
    return "lower" if a[0] < b[0] else "higher"


def small_sample_note(n: int, dim: int) -> str:
    """'' or a warning for a sample of n features of dimension dim."""
    if n < MIN_SAMPLES_PER_DIM * dim:
        return f"n={n} < {MIN_SAMPLES_PER_DIM}x{dim}-d features: FID is noisy at this size"
    return ""
