"""Seam metrics (issue #14): what a viewer sees where generated motion meets the previous motion.

The seam of a step is between frame s-1 (the last frame of S_p, real or previously generated) and frame
s (the first generated frame: the transition's first frame, or S_c's when there is no transition).
On body joint positions p (T, J, 3) in metres, at `fps`:
- jump (cm): mean over joints of |p[s] - p[s-1]|; `jump_max` is the fastest joint's.
- velocity mismatch (m/s): mean over joints of |v_after - v_before|, with v_before = (p[s-1] - p[s-2]) fps
  (the last velocity of S_p) and v_after = (p[s+1] - p[s]) fps (the first velocity of the generated
  motion). A pop at s with unchanged velocities on both sides gives 0 here: the jump measures the pop.
- speed after (m/s): mean joint speed over the FREEZE_FRAMES frame steps that follow the seam's jerk
  stencil (frames s-1 .. s+2, the stencil FlowMDM's jerk puts on the seam): steps s+2 -> s+2+FREEZE_FRAMES,
  i.e. frames s+3 .. s+6. The two steps right after the seam belong to the seam (a smoothing of kernel 5,
  like MACVAE's postprocessor, spreads a pop over them) and are in `speed_settle` (s -> s+2).
- speed before (m/s): mean joint speed over the step s-2 -> s-1; it is what the reference is matched on.

The reference is real in-clip motion at matched speed (`InClipReference`): every frame t of real
sequences whose stencil t-2 .. t+AFTER lies inside one clip (no clip junction inside) gives
(speed before, jump, velocity mismatch, speed after) as if t were a seam. A query's expected value is the
mean over the real stencils in its speed bin (quantile bins of the real speed before). Ratios are ratios
of sums over samples (mean generated / mean expected): `freeze_ratio` = speed after / expected real
speed after, so 1 is real, 0 is a frozen segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FREEZE_FRAMES = 4
FREEZE_OFFSET = 2  # frame steps after the seam that still belong to it (module docstring)
AFTER = FREEZE_OFFSET + FREEZE_FRAMES  # frames needed after the seam frame s
SPEED_BINS = 20
KEYS = ("jump_cm", "jump_max_cm", "velocity_mismatch", "speed_settle", "speed_after", "speed_before")


def _check(joints: np.ndarray, seam: int, fn: str) -> np.ndarray:
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3:
        raise ValueError(f"seams.{fn}: expected joints (T, J, 3), got shape {p.shape}")
    if not 2 <= seam <= p.shape[0] - AFTER - 1:
        raise ValueError(f"seams.{fn}: seam {seam} needs 2 frames before and {AFTER + 1} from it "
                         f"in a motion of {p.shape[0]} frames")
    return p


def seam_values(joints: np.ndarray, seam: int, fps: float) -> dict[str, float]:
    """The seam metrics of one motion (T, J, 3) whose first generated frame is `seam`."""
    p = _check(joints, seam, "seam_values")
    step = np.linalg.norm(p[seam] - p[seam - 1], axis=-1)  # (J,)
    v_before = (p[seam - 1] - p[seam - 2]) * fps  # (J, 3)
    v_after = (p[seam + 1] - p[seam]) * fps
    speed = np.linalg.norm(np.diff(p[seam:seam + AFTER + 1], axis=0), axis=-1) * fps  # (AFTER, J)
    return {"jump_cm": float(step.mean() * 100), "jump_max_cm": float(step.max() * 100),
            "velocity_mismatch": float(np.linalg.norm(v_after - v_before, axis=-1).mean()),
            "speed_settle": float(speed[:FREEZE_OFFSET].mean()), "speed_after": float(speed[FREEZE_OFFSET:].mean()),
            "speed_before": float(np.linalg.norm(v_before, axis=-1).mean())}


def seam_table(motions: list[np.ndarray], seams, fps: float) -> dict[str, np.ndarray]:
    """seam_values of many motions -> {metric: (N,) array}."""
    rows = [seam_values(m, int(s), fps) for m, s in zip(motions, seams, strict=True)]
    return {k: np.array([r[k] for r in rows], np.float64) for k in KEYS}


def in_clip_stencils(joints: np.ndarray, junctions=(), fps: float = 20.0) -> dict[str, np.ndarray]:
    """Every in-clip seam stencil of one real sequence (T, J, 3): t with frames t-2 .. t+AFTER
    all inside one clip (a junction frame j means frames j-1 and j belong to different clips)."""
    p = np.asarray(joints, dtype=np.float64)
    t_all = np.arange(2, p.shape[0] - AFTER)
    bad = np.zeros(p.shape[0] + 1, bool)
    for j in junctions:
        bad[int(j)] = True  # the pair (j-1, j) crosses clips
    t = np.array([t for t in t_all if not bad[t - 1:t + AFTER + 1].any()], np.int64)  # (M,)
    if len(t) == 0:
        return {k: np.zeros(0) for k in KEYS}
    speed = np.linalg.norm(np.diff(p, axis=0), axis=-1)  # (T-1, J): speed[k] = |p[k+1] - p[k]|
    vel = np.diff(p, axis=0) * fps  # (T-1, J, 3)
    step = speed[t - 1]  # (M, J): |p[t] - p[t-1]|
    settle = np.stack([speed[t + k] for k in range(FREEZE_OFFSET)], 0).mean(0)  # (M, J)
    after = np.stack([speed[t + k] for k in range(FREEZE_OFFSET, AFTER)], 0).mean(0)  # (M, J)
    return {"jump_cm": step.mean(-1) * 100, "jump_max_cm": step.max(-1) * 100,
            "velocity_mismatch": np.linalg.norm(vel[t] - vel[t - 2], axis=-1).mean(-1),
            "speed_settle": settle.mean(-1) * fps, "speed_after": after.mean(-1) * fps,
            "speed_before": speed[t - 2].mean(-1) * fps}


@dataclass
class InClipReference:
    """Real in-clip seam stencils, binned by the speed before the seam (module docstring)."""
    values: dict[str, np.ndarray]  # metric -> (M,) over real stencils
    edges: np.ndarray  # (SPEED_BINS + 1,) quantile edges of speed_before

    @classmethod
    def build(cls, stencils: list[dict[str, np.ndarray]], bins: int = SPEED_BINS) -> "InClipReference":
        vals = {k: np.concatenate([s[k] for s in stencils]) for k in stencils[0]} if stencils else {}
        if not vals or len(vals["speed_before"]) < bins:
            raise ValueError(f"seams.InClipReference: need at least {bins} real stencils, got "
                             f"{len(vals.get('speed_before', [])) if vals else 0}")
        edges = np.quantile(vals["speed_before"], np.linspace(0, 1, bins + 1))
        return cls(vals, edges)

    def _bin(self, speed: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.edges, speed, side="right") - 1, 0, len(self.edges) - 2)

    def expected(self, metric: str, speed_before: np.ndarray) -> np.ndarray:
        """(N,) mean real value of `metric` in each query's speed bin."""
        if metric not in self.values:
            raise KeyError(f"seams.InClipReference: no metric {metric!r} (have {sorted(self.values)})")
        ref_bin = self._bin(self.values["speed_before"])
        means = np.array([self.values[metric][ref_bin == b].mean() if (ref_bin == b).any() else np.nan
                          for b in range(len(self.edges) - 1)])
        return means[self._bin(np.asarray(speed_before, np.float64))]


def summarize(table: dict[str, np.ndarray], ref: InClipReference) -> dict[str, float]:
    """One sample of seams -> the reported figures: means, the fastest joint's median and p90, the
    matched real expectations and the ratios (ratio of sums)."""
    sb = table["speed_before"]
    out = {"jump_cm": float(table["jump_cm"].mean()),
           "jump_max_cm_median": float(np.median(table["jump_max_cm"])),
           "jump_max_cm_p90": float(np.percentile(table["jump_max_cm"], 90)),
           "velocity_mismatch": float(table["velocity_mismatch"].mean()),
           "speed_settle": float(table["speed_settle"].mean()), "speed_after": float(table["speed_after"].mean())}
    for metric, name in (("jump_cm", "jump"), ("velocity_mismatch", "velocity_mismatch"), ("speed_after", "speed_after"),
                         ("speed_settle", "speed_settle")):
        e = float(np.nanmean(ref.expected(metric, sb)))
        out[f"{name}_real_matched"] = e
        if name == "speed_after":
            out["freeze_ratio"] = out["speed_after"] / e if e > 0 else float("nan")
        elif name == "jump":
            out["jump_ratio"] = out["jump_cm"] / e if e > 0 else float("nan")
    return out
