"""Training losses of MACVAE and ACTOR; every weight lives in WEIGHTS (the train command's
`--weight NAME=VALUE` replaces one for a run; the checkpoint keeps the run's weights).

L = w_vertex L_V + w_pose L_P + w_accel L_acc + w_kl L_KL   (official: 1, 1, 1, 1e-5)
  (+ the issue #15 terms, each switched on by a model config flag, each named and weighted here:)
  + w_accel_ms2 L_acc_ms2 + w_foot L_foot + w_prior_vertex L_prior_V + w_seam L_seam
- L_V: L1 between predicted and true body vertices (differentiable FK + LBS of our body, on a fixed
  subset of vertices), mean over valid frames, vertices and axes.
- L_P: L1 on the 315-d frame vector (raw 6D and translation), mean over valid frames and channels.
- L_acc: as the official AccelLoss, the squared second difference of the PREDICTED vertices (a smoothness
  term), mean over frames whose three neighbours are valid; optional context frames (the last ground-truth
  frames of S_p for MACVAE) are prepended so the seam with the previous motion counts too.
- L_KL: KL(posterior || prior) of diagonal Gaussians, summed over latent dims and latents, mean over batch.
  With the config's kl_ramp its weight is kl_weight(progress): WEIGHTS.kl at the start, rising linearly
  to WEIGHTS.kl_final at KL_RAMP_END of the budget, so the prior is pulled onto the posterior while the
  decoder still learns (the prior path is what the page samples).
- L_acc_ms2 (accel_matched): mean over vertices of |a_pred - a_true| in m/s^2 (second difference x fps^2),
  the seam included through the context frames. Against the REAL acceleration, so it does not reward a
  freeze; in m/s^2 a one-frame 3.5 cm pop is ~14 m/s^2 at two frames, which at w 0.01 costs about as
  much as the whole window's vertex L1 (the official m/frame^2 square made it cost ~4e-5).
- L_foot (foot_contact): where the REAL foot joint (ankles, balls) is planted (speed < CONTACT_SPEED and
  within CONTACT_HEIGHT of its lowest level in the window), the predicted joint's speed in m/s.
- L_prior_V (prior_loss): L_V of a decode from a PRIOR sample (PrevNet + CurrNet, as the page samples).
- L_seam (prior_loss): on that prior decode, the first SEAM_FRAMES frames: vertex position L1 (m) plus
  the vertex velocity error in m/s / SEAM_VEL_SCALE, the velocity of frame 0 taken from the last S_p frame.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn

from ..geometry import kinematics
from ..geometry import rotations as rot

Tensor = torch.Tensor


@dataclass(frozen=True)
class LossWeights:
    vertex: float = 1.0
    pose: float = 1.0
    accel: float = 1.0
    kl: float = 1e-5
    kl_final: float = 1e-3    # end of the KL ramp (kl_ramp)
    accel_ms2: float = 0.01   # m/s^2 L1 (accel_matched)
    foot: float = 0.05        # m/s on planted frames (foot_contact)
    prior_vertex: float = 0.5  # m (prior_loss)
    seam: float = 1.0         # m + (m/s) / SEAM_VEL_SCALE (prior_loss)

    def to_dict(self) -> dict:
        return asdict(self)


WEIGHTS = LossWeights()


def with_overrides(base: LossWeights, specs: "list[str] | tuple[str, ...]") -> LossWeights:
    """base with 'name=value' overrides (the train command's --weight); an unknown name or a value that is
    not a finite number >= 0 is an error naming it."""
    names = set(base.to_dict())
    out = base.to_dict()
    for spec in specs:
        name, sep, value = spec.partition("=")
        if not sep or name not in names:
            raise ValueError(f"losses.with_overrides: expected NAME=VALUE with NAME one of {sorted(names)}, got {spec!r}")
        try:
            v = float(value)
        except ValueError:
            raise ValueError(f"losses.with_overrides: {name} needs a number, got {value!r}") from None
        if not np.isfinite(v) or v < 0:
            raise ValueError(f"losses.with_overrides: {name} must be a finite number >= 0, got {value!r}")
        out[name] = v
    return LossWeights(**out)


def set_weights(weights: LossWeights) -> None:
    """Make `weights` the module's WEIGHTS (what total() and kl_weight() use when given none)."""
    global WEIGHTS
    if not isinstance(weights, LossWeights):
        raise TypeError(f"losses.set_weights: expected LossWeights, got {type(weights).__name__}")
    WEIGHTS = weights
KL_RAMP_END = 0.5       # share of the budget at which the KL weight reaches kl_final
SEAM_FRAMES = 4         # frames after the seam in L_seam (the evaluation's freeze window)
SEAM_VEL_SCALE = 10.0   # (m/s) / 10: a 3.5 cm pop is 0.7 m/s -> 0.07, twice its 0.035 m position term
CONTACT_SPEED = 0.3     # m/s: a real foot slower than this ...
CONTACT_HEIGHT = 0.05   # m: ... and this close to its lowest level in the window is planted
FOOT_JOINTS = (7, 8, 10, 11)  # left/right ankle, left/right foot (ball)
FPS = 20.0


def kl_weight(progress: float, ramp: bool, weights: "LossWeights | None" = None) -> float:
    """The KL weight at `progress` (share of the training budget spent, 0..1)."""
    weights = WEIGHTS if weights is None else weights
    if not ramp:
        return weights.kl
    t = min(max(progress / KL_RAMP_END, 0.0), 1.0)
    return weights.kl + t * (weights.kl_final - weights.kl)


def vertex_subset(rest_positions: np.ndarray, count: int) -> np.ndarray:
    """Farthest-point sample of `count` vertex ids (deterministic, starts at the vertex nearest the
    centroid) so the subset covers the whole body."""
    v = np.asarray(rest_positions, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"losses.vertex_subset: rest_positions must be (N, 3), got {v.shape}")
    if not 1 <= count <= len(v):
        raise ValueError(f"losses.vertex_subset: count must lie in [1, {len(v)}], got {count}")
    ids = [int(np.argmin(((v - v.mean(0)) ** 2).sum(1)))]
    dist = ((v - v[ids[0]]) ** 2).sum(1)
    for _ in range(count - 1):
        i = int(np.argmax(dist))
        ids.append(i)
        dist = np.minimum(dist, ((v - v[i]) ** 2).sum(1))
    return np.array(sorted(ids), dtype=np.int64)


class BodyVertices(nn.Module):
    """frames (..., 315) -> world positions (..., M, 3) of a fixed vertex subset of a body asset.

    Only vertices skinned entirely to the first `joints` joints are sampled (default 22: the SMPL-H
    body through the wrists; the training motion has no fingers), so forward kinematics runs on
    those joints only. Positions are exactly export.geometry.kinematics FK + LBS for them."""

    def __init__(self, rest_joints, parents, positions, skin_indices, skin_weights, count: int = 256,
                 joints: int = 22):
        super().__init__()
        par = [int(p) for p in parents][:joints]
        if any(p >= joints for p in par):
            raise ValueError(f"losses.BodyVertices: the first {joints} joints must have parents among them")
        idx, w = np.asarray(skin_indices).astype(np.int64), np.asarray(skin_weights, dtype=np.float32)
        allowed = np.nonzero(((idx < joints) | (w == 0)).all(1))[0]
        if len(allowed) == 0:
            raise ValueError(f"losses.BodyVertices: no vertex is skinned to the first {joints} joints only")
        ids = allowed[vertex_subset(np.asarray(positions)[allowed], min(count, len(allowed)))]
        self.parents = par
        self.register_buffer("rest_joints", torch.as_tensor(np.asarray(rest_joints)[:joints], dtype=torch.float32))
        self.register_buffer("positions", torch.as_tensor(np.asarray(positions)[ids], dtype=torch.float32))
        dense = kinematics.blend_weights(torch.as_tensor(np.where(w[ids] > 0, idx[ids], 0)),
                                         torch.as_tensor(w[ids]), joints)
        self.register_buffer("weights", dense)  # (M, joints)
        self.register_buffer("vertex_ids", torch.as_tensor(ids))

    @classmethod
    def from_body(cls, body, count: int = 256) -> "BodyVertices":
        """From an export.body.asset.BodyAsset."""
        return cls(body.rest_joints, body.parents, body.positions, body.skin_indices, body.skin_weights, count)

    def forward(self, frames: Tensor) -> Tensor:
        return self.with_joints(frames)[0]

    def with_joints(self, frames: Tensor) -> tuple[Tensor, Tensor]:
        """frames (..., 315) -> vertices (..., M, 3) and joint positions (..., J, 3), one FK pass."""
        j = len(self.parents)
        d6 = frames[..., :6 * j].reshape(frames.shape[:-1] + (j, 6))  # (..., 315) -> (..., J, 6)
        g, p = kinematics.forward_kinematics(self.rest_joints, self.parents, rot.rot6d_to_matrix(d6),
                                             frames[..., 312:315])
        a = kinematics.skinning_transforms(g, p, self.rest_joints)  # (..., J, 3, 4)
        blended = torch.einsum("mj,...jab->...mab", self.weights, a)  # (..., M, 3, 4)
        # (..., M, 3, 3) x (M, 3) elementwise and summed: much faster than batched 3x3 matmuls on CPU
        return (blended[..., :3] * self.positions[:, None, :]).sum(-1) + blended[..., 3], p


def _mean_over(x: Tensor, valid: Tensor) -> Tensor:
    """Mean of x (B, L, ...) over frames where valid (B, L) and all trailing elements."""
    m = valid.to(x.dtype).reshape(valid.shape + (1,) * (x.dim() - 2))
    per_frame = x[0, 0].numel()
    return (x * m).sum() / (m.sum() * per_frame).clamp(min=1.0)


def motion_losses(pred: Tensor, target: Tensor, valid: Tensor, body: BodyVertices,
                  context: Tensor | None = None, accel_matched: bool = False,
                  foot_contact: bool = False) -> dict[str, Tensor]:
    """pred, target (B, L, 315); valid (B, L) bool (a prefix of each row); context (B, C, 315) frames
    that come just before frame 0 (ground truth, for the acceleration at the seam). accel_matched:
    the term `accel_ms2` replaces `accel`; foot_contact adds `foot`."""
    if pred.shape != target.shape or pred.dim() != 3 or pred.shape[-1] != 315:
        raise ValueError(f"losses.motion_losses: pred {tuple(pred.shape)} and target {tuple(target.shape)} "
                         "must both be (B, L, 315)")
    if valid.shape != pred.shape[:2] or valid.dtype != torch.bool:
        raise ValueError(f"losses.motion_losses: valid must be a bool (B, L) mask, got {valid.dtype} {tuple(valid.shape)}")
    v_pred, j_pred = body.with_joints(pred)  # (B, L, M, 3), (B, L, J, 3)
    with torch.no_grad():
        v_true, j_true = body.with_joints(target)
    out = {"vertex": _mean_over((v_pred - v_true).abs(), valid),
           "pose": _mean_over((pred - target).abs(), valid)}
    if context is not None:
        with torch.no_grad():
            v_ctx = body(context)  # (B, C, M, 3)
        v_seq, t_seq = torch.cat((v_ctx, v_pred), 1), torch.cat((v_ctx, v_true), 1)
        ok = torch.cat((torch.ones(valid.shape[0], context.shape[1], dtype=torch.bool, device=valid.device), valid), 1)
    else:
        v_seq, t_seq, ok = v_pred, v_true, valid
    acc = v_seq[:, 2:] - 2 * v_seq[:, 1:-1] + v_seq[:, :-2]  # (B, L'-2, M, 3)
    acc_ok = ok[:, 2:] & ok[:, 1:-1] & ok[:, :-2]
    if accel_matched:
        acc_true = t_seq[:, 2:] - 2 * t_seq[:, 1:-1] + t_seq[:, :-2]
        err = ((acc - acc_true) * FPS ** 2).norm(dim=-1, keepdim=True)  # (B, L'-2, M, 1) m/s^2
        out["accel_ms2"] = _mean_over(err, acc_ok)
    else:
        out["accel"] = _mean_over((acc ** 2).sum(-1, keepdim=True), acc_ok)
    if foot_contact:
        out["foot"] = foot_loss(j_pred, j_true, valid)
    return out


def planted(j_true: Tensor, valid: Tensor) -> Tensor:
    """Real foot joints (B, L, J, 3) -> (B, L-1, F) planted mask between frames t and t+1 (FOOT_JOINTS;
    speed < CONTACT_SPEED m/s and height within CONTACT_HEIGHT of the joint's lowest valid level)."""
    f = j_true[:, :, list(FOOT_JOINTS)]  # (B, L, F, 3)
    speed = (f[:, 1:] - f[:, :-1]).norm(dim=-1) * FPS  # (B, L-1, F)
    z = f[..., 2]
    lowest = torch.where(valid[..., None], z, torch.full_like(z, float("inf"))).amin(1, keepdim=True)  # (B, 1, F)
    low = (z[:, 1:] <= lowest + CONTACT_HEIGHT) & (z[:, :-1] <= lowest + CONTACT_HEIGHT)
    both = (valid[:, 1:] & valid[:, :-1])[..., None]
    return (speed < CONTACT_SPEED) & low & both


def foot_loss(j_pred: Tensor, j_true: Tensor, valid: Tensor) -> Tensor:
    """Mean predicted foot-joint speed (m/s) over the frames where the real foot is planted."""
    with torch.no_grad():
        m = planted(j_true, valid).to(j_pred.dtype)  # (B, L-1, F)
    f = j_pred[:, :, list(FOOT_JOINTS)]
    speed = (f[:, 1:] - f[:, :-1]).norm(dim=-1) * FPS  # (B, L-1, F)
    return (speed * m).sum() / m.sum().clamp(min=1.0)


def prior_terms(pred: Tensor, target: Tensor, last_prev: Tensor, valid: Tensor,
                body: BodyVertices) -> dict[str, Tensor]:
    """L_prior_V and L_seam of a decode from the prior, pred/target (B, L, 315), last_prev (B, 315)."""
    v_pred = body(pred)  # (B, L, M, 3)
    with torch.no_grad():
        v_true = body(target)
    return {"prior_vertex": _mean_over((v_pred - v_true).abs(), valid),
            "seam": seam_loss(pred, target, last_prev, valid, body)}


def seam_loss(pred: Tensor, target: Tensor, last_prev: Tensor, valid: Tensor, body: BodyVertices,
              frames: int = SEAM_FRAMES) -> Tensor:
    """The first `frames` output frames of pred vs target (B, L, 315), last_prev (B, 315) the last S_p
    frame: vertex L1 (m) + vertex velocity error (m/s) / SEAM_VEL_SCALE, velocity of frame 0 from last_prev."""
    k = min(frames, pred.shape[1])
    v_pred = body(torch.cat((last_prev[:, None], pred[:, :k]), 1))  # (B, 1+k, M, 3)
    with torch.no_grad():
        v_true = body(torch.cat((last_prev[:, None], target[:, :k]), 1))
    ok = valid[:, :k]
    pos = _mean_over((v_pred[:, 1:] - v_true[:, 1:]).abs(), ok)
    vel = ((v_pred[:, 1:] - v_pred[:, :-1]) - (v_true[:, 1:] - v_true[:, :-1])) * FPS  # (B, k, M, 3) m/s
    return pos + _mean_over(vel.abs(), ok) / SEAM_VEL_SCALE


def kl_divergence(post_mu: Tensor, post_logvar: Tensor, prior_mu: Tensor, prior_logvar: Tensor) -> Tensor:
    """KL(N(post) || N(prior)) for (B, K, D) tensors: sum over K and D, mean over B."""
    kl = 0.5 * (prior_logvar - post_logvar
                + (post_logvar.exp() + (post_mu - prior_mu) ** 2) / prior_logvar.exp() - 1.0)
    return kl.sum(dim=tuple(range(1, kl.dim()))).mean()


def total(terms: dict[str, Tensor], weights: LossWeights | None = None, kl: float | None = None) -> Tensor:
    """Weighted sum of the named loss terms (the LossWeights field names; weights: WEIGHTS if None; kl: the
    scheduled KL weight)."""
    w = (WEIGHTS if weights is None else weights).to_dict()
    if kl is not None:
        w["kl"] = kl
    unknown = set(terms) - set(w) | ({"kl_final"} & set(terms))
    if unknown:
        raise ValueError(f"losses.total: unknown loss terms {sorted(unknown)}")
    return sum(w[k] * v for k, v in terms.items())
