"""Recognizer logits and FID features of world-frame motions: forward kinematics through EvalData,
then the recognizer (recognizer.py). Shared by the evaluation (evaluate.py) and the variant check
(variants.py)."""

from __future__ import annotations

import numpy as np

from . import metrics
from .eval_data import FOOT_JOINTS, EvalData


class Recognize:
    """Recognizer logits/features of lists of world-frame motions (FK through EvalData)."""

    def __init__(self, recognizer, data: EvalData):
        self.model, self.data = recognizer, data
        self.max_len = recognizer.config.max_len
        if list(recognizer.config.labels) != list(data.labels):
            raise ValueError(f"recognize.Recognize: recognizer labels {recognizer.config.labels} differ from the corpus "
                             f"labels {data.labels}")

    def __call__(self, motions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        j, ln = self.data.joints(motions, self.max_len)
        return self.model.predict(j, ln)

    def with_foot(self, motions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
        """(logits, features, (foot height, penetration)) with one forward kinematics pass."""
        j, ln = self.data.joints(motions)
        lg, ft = self.model.predict(j[:, :self.max_len], np.minimum(ln, self.max_len))
        hp = np.array([metrics.foot_height(j[i, :ln[i]], FOOT_JOINTS) for i in range(len(ln))])
        return lg, ft, (float(hp[:, 0].mean()), float(hp[:, 1].mean()))
