"""Repeated measurements -> the [mean, low, high] triples of reports/eval.json (issue #14).

`Collector.add(key, value)` once per repetition; `triples()` gives metrics.mean_interval over the
finite values of each key (NaN = nothing to measure in that repetition, e.g. no sample of a label),
[m, m, m] when only one repetition measured it, and drops keys never measured. `add_steps(key, k,
value)` fills per-step lists (long-term): each step becomes a triple, or None when never measured.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from . import metrics


def triple(values) -> list[float] | None:
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], np.float64)
    if v.size == 0:
        return None
    if v.size == 1:
        return [float(v[0])] * 3
    return metrics.mean_interval(v)


class Collector:
    def __init__(self) -> None:
        self.values: dict[str, list[float]] = defaultdict(list)
        self.steps: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
        self.n_steps: dict[str, int] = {}

    def add(self, key: str, value) -> None:
        self.values[key].append(float(value))

    def add_steps(self, key: str, step: int, value, n_steps: int) -> None:
        self.steps[key][step].append(float(value))
        self.n_steps[key] = n_steps

    def triples(self) -> dict:
        out = {}
        for k, v in self.values.items():
            t = triple(v)
            if t is not None:
                out[k] = t
        for k, per in self.steps.items():
            out[k] = [triple(per.get(s, [])) for s in range(self.n_steps[k])]
        return out
