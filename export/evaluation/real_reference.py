"""Real in-clip references for the seam, smoothness and foot metrics (issue #14), from the real test
sequences (EvalData.sequences["test"]: whole continuous sequences with their clip junction frames).

- `seam`: seams.InClipReference over every in-clip stencil (matched speed).
- `jerk_in_clip` / `jerk_junction`: the FlowMDM jerk of every stencil inside one clip / crossing a clip
  junction; the mean of the first is the AUJ reference, the second is reported apart.
- `in_clip_curves(n, rng)`: n jerk curves at random in-clip positions, aligned as a seam would be, so
  a real sample of any size gets the same PJ / AUJ treatment as a generated one (the noise floor).
- `junction_curves()`: curves aligned at every clip junction (what a real clip seam looks like).
- `skate`, `foot_height`, `penetration`: foot_metrics over the real test sequences.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import foot_metrics, seams, smoothness


@dataclass
class RealReference:
    seam: seams.InClipReference
    jerk_in_clip: np.ndarray
    jerk_junction: np.ndarray
    skate: float
    foot_height: float
    penetration: float
    joints: list[np.ndarray]  # per sequence (T, 22, 3)
    positions: list[tuple[int, int]]  # (sequence, seam) with an in-clip curve window around it
    junction_positions: list[tuple[int, int]]
    fps: float

    @classmethod
    def build(cls, data, fps: float) -> "RealReference":
        seqs = data.sequences.get("test") or []
        if not seqs:
            raise ValueError("eval_reference.RealReference: EvalData has no real test sequences")
        joints = [data.joints([f])[0][0] for f, _ in seqs]  # each (T, 22, 3)
        stencils, inside, cross, pos, jpos = [], [], [], [], []
        for k, (j, (_, junc)) in enumerate(zip(joints, seqs)):
            stencils.append(seams.in_clip_stencils(j, junc, fps))
            a, b = smoothness.in_clip_jerk(j, fps, junc)
            inside.append(a)
            cross.append(b)
            bad = np.zeros(len(j) + 1, bool)
            bad[list(junc)] = True
            lo, hi = smoothness.BEFORE, len(j) - smoothness.WINDOW
            for s in range(lo, hi):
                if not bad[s - smoothness.BEFORE + 1:s + smoothness.WINDOW].any():
                    pos.append((k, s))
            jpos += [(k, int(x)) for x in junc if smoothness.BEFORE <= x < len(j) - smoothness.WINDOW]
        n_skate = [foot_metrics.skate(j, fps) for j in joints]
        hp = np.array([foot_metrics.height_and_penetration(j) for j in joints])
        w = np.array([len(j) for j in joints], np.float64)
        return cls(seams.InClipReference.build(stencils), np.concatenate(inside), np.concatenate(cross),
                   sum(a for a, _ in n_skate) / max(1, sum(b for _, b in n_skate)),
                   float((hp[:, 0] * w).sum() / w.sum()), float((hp[:, 1] * w).sum() / w.sum()),
                   joints, pos, jpos, fps)

    @property
    def jerk_mean(self) -> float:
        return float(self.jerk_in_clip.mean())

    def in_clip_curves(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """(n, WINDOW) jerk curves at random in-clip positions."""
        pick = rng.choice(len(self.positions), size=n, replace=len(self.positions) < n)
        return np.stack([smoothness.seam_curve(self.joints[k], s, self.fps)
                         for k, s in (self.positions[i] for i in pick)])

    def junction_curves(self) -> np.ndarray:
        """(M, WINDOW) jerk curves aligned at the clip junctions of the real test sequences."""
        if not self.junction_positions:
            return np.zeros((0, smoothness.WINDOW))
        return np.stack([smoothness.seam_curve(self.joints[k], s, self.fps) for k, s in self.junction_positions])
