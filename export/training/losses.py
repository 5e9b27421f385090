"""Training losses of MACVAE and ACTOR; every weight lives in WEIGHTS.

L = w_vertex L_V + w_pose L_P + w_accel L_acc + w_kl L_KL   (official: 1, 1, 1, 1e-5)
- L_V: L1 between predicted and true body vertices (differentiable FK + LBS of our body, on a fixed
  subset of vertices), mean over valid frames, vertices and axes.
- L_P: L1 on the 315-d frame vector (raw 6D and translation), mean over valid frames and channels.
- L_acc: as the official AccelLoss, the squared second difference of the PREDICTED vertices (a smoothness
  term), mean over frames whose three neighbours are valid; optional context frames (the last ground-truth
  frames of S_p for MACVAE) are prepended so the seam with the previous motion counts too.
- L_KL: KL(posterior || prior) of diagonal Gaussians, summed over latent dims and latents, mean over batch.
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

    def to_dict(self) -> dict:
        return asdict(self)


WEIGHTS = LossWeights()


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
        j = len(self.parents)
        d6 = frames[..., :6 * j].reshape(frames.shape[:-1] + (j, 6))  # (..., 315) -> (..., J, 6)
        g, p = kinematics.forward_kinematics(self.rest_joints, self.parents, rot.rot6d_to_matrix(d6),
                                             frames[..., 312:315])
        a = kinematics.skinning_transforms(g, p, self.rest_joints)  # (..., J, 3, 4)
        blended = torch.einsum("mj,...jab->...mab", self.weights, a)  # (..., M, 3, 4)
        # (..., M, 3, 3) x (M, 3) elementwise and summed: much faster than batched 3x3 matmuls on CPU
        return (blended[..., :3] * self.positions[:, None, :]).sum(-1) + blended[..., 3]


def _mean_over(x: Tensor, valid: Tensor) -> Tensor:
    """Mean of x (B, L, ...) over frames where valid (B, L) and all trailing elements."""
    m = valid.to(x.dtype).reshape(valid.shape + (1,) * (x.dim() - 2))
    per_frame = x[0, 0].numel()
    return (x * m).sum() / (m.sum() * per_frame).clamp(min=1.0)


def motion_losses(pred: Tensor, target: Tensor, valid: Tensor, body: BodyVertices,
                  context: Tensor | None = None) -> dict[str, Tensor]:
    """pred, target (B, L, 315); valid (B, L) bool (a prefix of each row); context (B, C, 315) frames
    that come just before frame 0 (ground truth, for the acceleration at the seam)."""
    if pred.shape != target.shape or pred.dim() != 3 or pred.shape[-1] != 315:
        raise ValueError(f"losses.motion_losses: pred {tuple(pred.shape)} and target {tuple(target.shape)} "
                         "must both be (B, L, 315)")
    if valid.shape != pred.shape[:2] or valid.dtype != torch.bool:
        raise ValueError(f"losses.motion_losses: valid must be a bool (B, L) mask, got {valid.dtype} {tuple(valid.shape)}")
    v_pred = body(pred)  # (B, L, M, 3)
    with torch.no_grad():
        v_true = body(target)
    out = {"vertex": _mean_over((v_pred - v_true).abs(), valid),
           "pose": _mean_over((pred - target).abs(), valid)}
    if context is not None:
        with torch.no_grad():
            v_ctx = body(context)  # (B, C, M, 3)
        v_seq = torch.cat((v_ctx, v_pred), 1)
        ok = torch.cat((torch.ones(valid.shape[0], context.shape[1], dtype=torch.bool, device=valid.device), valid), 1)
    else:
        v_seq, ok = v_pred, valid
    acc = v_seq[:, 2:] - 2 * v_seq[:, 1:-1] + v_seq[:, :-2]  # (B, L'-2, M, 3)
    acc_ok = ok[:, 2:] & ok[:, 1:-1] & ok[:, :-2]
    out["accel"] = _mean_over((acc ** 2).sum(-1, keepdim=True), acc_ok)
    return out


def kl_divergence(post_mu: Tensor, post_logvar: Tensor, prior_mu: Tensor, prior_logvar: Tensor) -> Tensor:
    """KL(N(post) || N(prior)) for (B, K, D) tensors: sum over K and D, mean over B."""
    kl = 0.5 * (prior_logvar - post_logvar
                + (post_logvar.exp() + (post_mu - prior_mu) ** 2) / prior_logvar.exp() - 1.0)
    return kl.sum(dim=tuple(range(1, kl.dim()))).mean()


def total(terms: dict[str, Tensor], weights: LossWeights = WEIGHTS) -> Tensor:
    """Weighted sum of the named loss terms (vertex, pose, accel, kl)."""
    w = weights.to_dict()
    unknown = set(terms) - set(w)
    if unknown:
        raise ValueError(f"losses.total: unknown loss terms {sorted(unknown)}")
    return sum(w[k] * v for k, v in terms.items())
