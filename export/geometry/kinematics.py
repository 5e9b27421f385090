"""Forward kinematics, skinning transforms and linear blend skinning (docs/contracts.md).

G_0 = R0, p_0 = J_0 + x;  G_j = G_P[j] R_j, p_j = p_P[j] + G_P[j] (J_j - J_P[j]);
A_j = [G_j | p_j - G_j J_j];  v = sum_k w_k A_{i_k} [v_rest; 1].
All functions are batched over leading dims and differentiable.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch

from . import frame as frame_mod

Tensor = torch.Tensor


def _tensor(x, name: str, fn: str, dtype: torch.dtype | None = None) -> Tensor:
    if isinstance(x, np.ndarray):
        x = torch.from_numpy(np.ascontiguousarray(x))
    if not isinstance(x, torch.Tensor):
        raise TypeError(f"kinematics.{fn}: {name} must be a tensor or array, got {type(x).__name__}")
    return x if dtype is None else x.to(dtype)


def _check_parents(parents: Sequence[int], n: int, fn: str) -> list[int]:
    par = [int(p) for p in (parents.tolist() if hasattr(parents, "tolist") else parents)]
    if len(par) != n:
        raise ValueError(f"kinematics.{fn}: {len(par)} parents for {n} joints")
    if par[0] != -1:
        raise ValueError(f"kinematics.{fn}: joint 0 must be the root (parent -1), got {par[0]}")
    for j in range(1, n):
        if not 0 <= par[j] < j:
            raise ValueError(f"kinematics.{fn}: parent of joint {j} is {par[j]}; parents must precede children")
    return par


def forward_kinematics(rest_joints: Tensor, parents: Sequence[int], rotations: Tensor,
                       trans: Tensor) -> tuple[Tensor, Tensor]:
    """World rotations and joint positions.

    rest_joints (J, 3) or (..., J, 3) body frame; rotations (..., J, 3, 3) with index 0 the global
    orientation and 1.. local rotations; trans (..., 3).
    Returns G (..., J, 3, 3) and positions (..., J, 3).
    """
    rotations = _tensor(rotations, "rotations", "forward_kinematics")
    n = rotations.shape[-3]
    if rotations.dim() < 3 or rotations.shape[-2:] != (3, 3):
        raise ValueError(f"kinematics.forward_kinematics: rotations must be (..., J, 3, 3), got {tuple(rotations.shape)}")
    rest = _tensor(rest_joints, "rest_joints", "forward_kinematics", rotations.dtype).to(rotations.device)
    trans = _tensor(trans, "trans", "forward_kinematics", rotations.dtype).to(rotations.device)
    if rest.shape[-2:] != (n, 3):
        raise ValueError(f"kinematics.forward_kinematics: rest_joints must be (..., {n}, 3), got {tuple(rest.shape)}")
    if trans.shape[-1] != 3:
        raise ValueError(f"kinematics.forward_kinematics: trans must be (..., 3), got {tuple(trans.shape)}")
    par = _check_parents(parents, n, "forward_kinematics")
    batch = torch.broadcast_shapes(rotations.shape[:-3], rest.shape[:-2], trans.shape[:-1])
    rotations = rotations.expand(batch + (n, 3, 3))
    rest = rest.expand(batch + (n, 3))
    trans = trans.expand(batch + (3,))
    g: list[Tensor] = [rotations[..., 0, :, :]]
    p: list[Tensor] = [rest[..., 0, :] + trans]
    for j in range(1, n):
        q = par[j]
        g.append(g[q] @ rotations[..., j, :, :])
        offset = (rest[..., j, :] - rest[..., q, :])[..., None]  # (..., 3, 1)
        p.append(p[q] + (g[q] @ offset)[..., 0])
    return torch.stack(g, -3), torch.stack(p, -2)


def forward_kinematics_frames(frames: Tensor, rest_joints: Tensor,
                              parents: Sequence[int]) -> tuple[Tensor, Tensor]:
    """FK from 315-d frames (..., 315): returns G (..., 52, 3, 3), positions (..., 52, 3)."""
    rotations, trans = frame_mod.unpack(frames)
    return forward_kinematics(rest_joints, parents, rotations, trans)


def skinning_transforms(world_rotations: Tensor, positions: Tensor, rest_joints: Tensor) -> Tensor:
    """A_j = [G_j | p_j - G_j J_j]: (..., J, 3, 3), (..., J, 3), (J, 3) -> (..., J, 3, 4)."""
    g = _tensor(world_rotations, "world_rotations", "skinning_transforms")
    p = _tensor(positions, "positions", "skinning_transforms", g.dtype)
    rest = _tensor(rest_joints, "rest_joints", "skinning_transforms", g.dtype).to(g.device)
    if g.shape[-2:] != (3, 3) or p.shape[-1] != 3 or g.shape[:-2] != p.shape[:-1]:
        raise ValueError("kinematics.skinning_transforms: expected G (..., J, 3, 3) and p (..., J, 3), got "
                         f"{tuple(g.shape)} and {tuple(p.shape)}")
    t = p - (g @ rest[..., None])[..., 0]  # (..., J, 3)
    return torch.cat((g, t[..., None]), -1)


def blend_weights(skin_indices: Tensor, skin_weights: Tensor, num_joints: int) -> Tensor:
    """Dense (M, J) weight matrix from (M, K) indices and weights (repeated indices add up)."""
    idx = _tensor(skin_indices, "skin_indices", "blend_weights").long()
    w = _tensor(skin_weights, "skin_weights", "blend_weights")
    if idx.shape != w.shape or idx.dim() != 2:
        raise ValueError(f"kinematics.blend_weights: indices {tuple(idx.shape)} and weights "
                         f"{tuple(w.shape)} must both be (M, K)")
    if idx.numel() and (int(idx.min()) < 0 or int(idx.max()) >= num_joints):
        raise ValueError(f"kinematics.blend_weights: skin index out of range [0, {num_joints}): "
                         f"min {int(idx.min())}, max {int(idx.max())}")
    dense = torch.zeros(idx.shape[0], num_joints, dtype=w.dtype, device=w.device)
    return dense.scatter_add(1, idx, w)


def lbs(transforms: Tensor, rest_positions: Tensor, skin_indices: Tensor, skin_weights: Tensor,
        vertex_ids: Tensor | None = None) -> Tensor:
    """Linear blend skinning of (a subset of) vertices.

    transforms (..., J, 3, 4) from skinning_transforms; rest_positions (N, 3); skin_indices (N, K);
    skin_weights (N, K); vertex_ids (M,) optional subset. Returns (..., M, 3) (M = N without ids).
    """
    a = _tensor(transforms, "transforms", "lbs")
    if a.dim() < 3 or a.shape[-2:] != (3, 4):
        raise ValueError(f"kinematics.lbs: transforms must be (..., J, 3, 4), got {tuple(a.shape)}")
    v = _tensor(rest_positions, "rest_positions", "lbs", a.dtype).to(a.device)
    idx = _tensor(skin_indices, "skin_indices", "lbs").to(a.device)
    w = _tensor(skin_weights, "skin_weights", "lbs", a.dtype).to(a.device)
    if v.dim() != 2 or v.shape[1] != 3:
        raise ValueError(f"kinematics.lbs: rest_positions must be (N, 3), got {tuple(v.shape)}")
    if vertex_ids is not None:
        ids = _tensor(vertex_ids, "vertex_ids", "lbs").long().to(a.device)
        if ids.numel() and (int(ids.min()) < 0 or int(ids.max()) >= v.shape[0]):
            raise ValueError(f"kinematics.lbs: vertex id out of range [0, {v.shape[0]})")
        v, idx, w = v[ids], idx[ids], w[ids]
    dense = blend_weights(idx, w, a.shape[-3])  # (M, J)
    flat = a.reshape(a.shape[:-2] + (12,))  # (..., J, 3, 4) -> (..., J, 12)
    blended = torch.matmul(dense, flat)  # (M, J) @ (..., J, 12) -> (..., M, 12)
    blended = blended.reshape(blended.shape[:-1] + (3, 4))  # (..., M, 12) -> (..., M, 3, 4)
    vh = torch.cat((v, torch.ones_like(v[:, :1])), -1)  # (M, 4) homogeneous rest positions
    return (blended * vh[:, None, :]).sum(-1)


def skin_frames(frames: Tensor, rest_joints: Tensor, parents: Sequence[int], rest_positions: Tensor,
                skin_indices: Tensor, skin_weights: Tensor,
                vertex_ids: Tensor | None = None) -> tuple[Tensor, Tensor]:
    """Frames (..., 315) -> (joint positions (..., 52, 3), vertices (..., M, 3))."""
    g, p = forward_kinematics_frames(frames, rest_joints, parents)
    a = skinning_transforms(g, p, rest_joints)
    return p, lbs(a, rest_positions, skin_indices, skin_weights, vertex_ids)
