"""Evaluation metrics as the field defines them (DESIGN §7): FID, top-k accuracy, diversity,
multimodality, jerk, foot height and the 95% interval of repeated measurements.

Everything here is plain numpy on arrays already produced by the recognizer or by forward kinematics;
no model and no corpus is needed.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import linalg, stats

DIVERSITY_PAIRS = 200  # official: 200 random pairs
MULTIMODALITY_PAIRS = 20  # official: 20 same-label pairs per label


def _as_2d(name: str, x: np.ndarray) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2:
        raise ValueError(f"metrics.{name}: expected a 2-D (N, D) feature array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"metrics.{name}: features contain NaN or inf")
    return a


def gaussian_stats(features: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (D,) and covariance (D, D) of features (N, D), N >= 2."""
    f = _as_2d("gaussian_stats", features)
    if f.shape[0] < 2:
        raise ValueError(f"metrics.gaussian_stats: need at least 2 samples, got {f.shape[0]}")
    return f.mean(axis=0), np.cov(f, rowvar=False).reshape(f.shape[1], f.shape[1])


def frechet_distance(mu1: np.ndarray, sigma1: np.ndarray, mu2: np.ndarray, sigma2: np.ndarray) -> float:
    """Fréchet distance between N(mu1, sigma1) and N(mu2, sigma2):
    |mu1 - mu2|^2 + tr(sigma1 + sigma2 - 2 (sigma1 sigma2)^(1/2))."""
    mu1, mu2 = np.atleast_1d(mu1).astype(np.float64), np.atleast_1d(mu2).astype(np.float64)
    s1, s2 = np.atleast_2d(sigma1).astype(np.float64), np.atleast_2d(sigma2).astype(np.float64)
    d = mu1.shape[0]
    if mu2.shape != (d,) or s1.shape != (d, d) or s2.shape != (d, d):
        raise ValueError(
            f"metrics.frechet_distance: shapes disagree: mu1 {mu1.shape}, mu2 {mu2.shape}, "
            f"sigma1 {s1.shape}, sigma2 {s2.shape}")
    diff = mu1 - mu2
    with warnings.catch_warnings():  # near-singular products are handled below, not warned about
        warnings.simplefilter("ignore")
        covmean = linalg.sqrtm(s1 @ s2)
    if not np.all(np.isfinite(covmean)):
        # Singular product: regularise both covariances a little (as the reference implementation).
        eps = 1e-6 * np.eye(d)
        covmean = linalg.sqrtm((s1 + eps) @ (s2 + eps))
    covmean = np.real(covmean)
    value = float(diff @ diff + np.trace(s1) + np.trace(s2) - 2.0 * np.trace(covmean))
    return max(value, 0.0)


def fid(features_a: np.ndarray, features_b: np.ndarray) -> float:
    """FID between two feature sets (N_a, D) and (N_b, D)."""
    a, b = _as_2d("fid", features_a), _as_2d("fid", features_b)
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"metrics.fid: feature sizes differ: {a.shape[1]} vs {b.shape[1]}")
    return frechet_distance(*gaussian_stats(a), *gaussian_stats(b))


def topk_accuracy(logits: np.ndarray, labels: np.ndarray, k: int = 1) -> float:
    """Fraction of rows whose true label is among the k highest logits. logits (N, C), labels (N,)."""
    lg = _as_2d("topk_accuracy", logits)
    lab = np.asarray(labels).astype(np.int64).reshape(-1)
    if lab.shape[0] != lg.shape[0]:
        raise ValueError(f"metrics.topk_accuracy: {lg.shape[0]} logits rows but {lab.shape[0]} labels")
    if not 1 <= k <= lg.shape[1]:
        raise ValueError(f"metrics.topk_accuracy: k={k} outside [1, {lg.shape[1]}]")
    if lab.size and (lab.min() < 0 or lab.max() >= lg.shape[1]):
        raise ValueError(f"metrics.topk_accuracy: label outside [0, {lg.shape[1]}): {lab.min()}..{lab.max()}")
    if lab.size == 0:
        raise ValueError("metrics.topk_accuracy: no samples")
    topk = np.argsort(-lg, axis=1, kind="stable")[:, :k]
    return float(np.mean(np.any(topk == lab[:, None], axis=1)))


def diversity(features: np.ndarray, rng: np.random.Generator, pairs: int = DIVERSITY_PAIRS) -> float:
    """Mean Euclidean feature distance over `pairs` random pairs (drawn with replacement, distinct)."""
    f = _as_2d("diversity", features)
    n = f.shape[0]
    if n < 2:
        raise ValueError(f"metrics.diversity: need at least 2 samples, got {n}")
    i = rng.integers(0, n, size=pairs)
    j = (i + rng.integers(1, n, size=pairs)) % n  # j != i
    return float(np.mean(np.linalg.norm(f[i] - f[j], axis=1)))


def multimodality(features: np.ndarray, labels: np.ndarray, rng: np.random.Generator,
                  pairs_per_label: int = MULTIMODALITY_PAIRS) -> float:
    """Mean feature distance over `pairs_per_label` random same-label pairs per label, averaged over
    the labels that have at least 2 samples (the official code divides by all labels, absent ones too;
    we average over the labels present)."""
    f = _as_2d("multimodality", features)
    lab = np.asarray(labels).astype(np.int64).reshape(-1)
    if lab.shape[0] != f.shape[0]:
        raise ValueError(f"metrics.multimodality: {f.shape[0]} features but {lab.shape[0]} labels")
    per_label = []
    for c in np.unique(lab):
        idx = np.flatnonzero(lab == c)
        if idx.size < 2:
            continue
        a = rng.integers(0, idx.size, size=pairs_per_label)
        b = (a + rng.integers(1, idx.size, size=pairs_per_label)) % idx.size
        per_label.append(np.mean(np.linalg.norm(f[idx[a]] - f[idx[b]], axis=1)))
    if not per_label:
        raise ValueError("metrics.multimodality: no label has 2 or more samples")
    return float(np.mean(per_label))


def mean_interval(values, confidence: float = 0.95) -> list[float]:
    """[mean, low, high]: the Student-t confidence interval of the mean of repeated measurements."""
    v = np.asarray(values, dtype=np.float64).reshape(-1)
    if v.size < 2:
        raise ValueError(f"metrics.mean_interval: need at least 2 repetitions, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"metrics.mean_interval: non-finite value in {v.tolist()}")
    m = float(v.mean())
    sem = float(stats.sem(v))
    if sem == 0.0:
        return [m, m, m]
    half = float(stats.t.ppf(0.5 + confidence / 2.0, df=v.size - 1)) * sem
    return [m, m - half, m + half]


def jerk_curve(joints: np.ndarray, fps: float) -> np.ndarray:
    """Jerk magnitude per frame: joints (..., T, J, 3) in metres -> (..., T-3) in m/s^3, the mean over
    joints of |third finite difference| * fps^3. Entry i uses frames i..i+3."""
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim < 3 or p.shape[-1] != 3 or p.shape[-3] < 4:
        raise ValueError(f"metrics.jerk_curve: expected (..., T>=4, J, 3) joints, got shape {p.shape}")
    d3 = p[..., 3:, :, :] - 3.0 * p[..., 2:-1, :, :] + 3.0 * p[..., 1:-2, :, :] - p[..., :-3, :, :]
    return np.linalg.norm(d3, axis=-1).mean(axis=-1) * fps ** 3


def transition_jerk(joints: np.ndarray, start: int, end: int, fps: float) -> tuple[float, float]:
    """(peak, area) of the jerk curve over the transition frames [start, end) of one motion
    (T, J, 3): every third-difference stencil that touches a transition frame counts, so the seams
    with the neighbouring motions are included. Area = sum of jerk * (1/fps) (m/s^2)."""
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim != 3:
        raise ValueError(f"metrics.transition_jerk: expected (T, J, 3) joints, got shape {p.shape}")
    t = p.shape[0]
    if not 0 <= start < end <= t:
        raise ValueError(f"metrics.transition_jerk: window [{start}, {end}) outside [0, {t}]")
    curve = jerk_curve(p, fps)
    lo, hi = max(0, start - 3), min(t - 3, end)
    if hi <= lo:
        raise ValueError(f"metrics.transition_jerk: motion of {t} frames too short for window [{start}, {end})")
    seg = curve[lo:hi]
    return float(seg.max()), float(seg.sum() / fps)


def foot_height(joints: np.ndarray, foot_joints: tuple[int, ...], ground: float = 0.0) -> tuple[float, float]:
    """(height, penetration) of a motion (T, J, 3) with Z up: height = mean over frames of the lowest
    foot joint's z above `ground`; penetration = mean over frames of how far that joint is below it."""
    p = np.asarray(joints, dtype=np.float64)
    if p.ndim != 3 or p.shape[-1] != 3 or p.shape[0] < 1:
        raise ValueError(f"metrics.foot_height: expected (T, J, 3) joints, got shape {p.shape}")
    if not foot_joints or max(foot_joints) >= p.shape[1] or min(foot_joints) < 0:
        raise ValueError(f"metrics.foot_height: foot joints {foot_joints} outside [0, {p.shape[1]})")
    low = p[:, list(foot_joints), 2].min(axis=1) - ground  # (T,)
    return float(low.mean()), float(np.maximum(-low, 0.0).mean())
