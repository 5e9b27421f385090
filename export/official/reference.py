"""The contract's macvae step computed the official way: masks.py batch -> CVAE.generate (boolean
mask indexing as models/model.py) -> frames [l_p, l_p + l_t + l_c) moved to the front, the official
6D (columns, transforms.py rot6d_to_axis_angle) re-expressed as our 6D (rows) in numpy float64.

An implementation independent of wrapper.py's gathers, used to check the ONNX graph against.
"""

from __future__ import annotations

import numpy as np
import torch

from export.official import masks
from export.official.replica import CVAE, NUM_JOINTS, OUT_FRAME


def official6d_to_rows_numpy(x: np.ndarray) -> np.ndarray:
    """[..., 6] official 6D -> [..., 6] ours: Gram-Schmidt on the columns (x[0::2], x[1::2])."""
    x = x.astype(np.float64)
    a1, a2 = x[..., 0::2], x[..., 1::2]
    b1 = a1 / np.maximum(np.linalg.norm(a1, axis=-1, keepdims=True), 1e-12)
    a2 = a2 - (b1 * a2).sum(-1, keepdims=True) * b1
    b2 = a2 / np.maximum(np.linalg.norm(a2, axis=-1, keepdims=True), 1e-12)
    b3 = np.cross(b1, b2)
    m = np.stack((b1, b2, b3), axis=-1)  # columns
    return np.concatenate((m[..., 0, :], m[..., 1, :]), axis=-1)


def reference_motion(cvae: CVAE, label_ids: list[int], prev_aa: torch.Tensor, prev_trans: torch.Tensor,
                     lengths: torch.Tensor, action: torch.Tensor, z_p: torch.Tensor, z_c: torch.Tensor) -> np.ndarray:
    """prev_aa [B, W, 156] axis-angle, prev_trans [B, W, 3], lengths [B, 3] (l_p, l_t, l_c),
    action [B] manifest indices, z_p, z_c [B, d] -> motion [B, W, 315] (ours, zero after l_t + l_c)."""
    ids = torch.tensor(label_ids, dtype=torch.int64)[action]
    batch = masks.generation_batch(prev_aa, prev_trans, lengths, ids, transition_id=cvae.cfg.transition_id,
                                   s1_end_len=cvae.cfg.s1_end_len)
    window = cvae.generate(batch, torch.stack((z_p, z_c), dim=1))["window"].numpy()  # [B, W, 315]
    b, w = window.shape[:2]
    out = np.zeros((b, w, OUT_FRAME), np.float64)
    for i in range(b):
        lp, lt, lc = (int(v) for v in lengths[i])
        frames = window[i, lp: lp + lt + lc]
        six = official6d_to_rows_numpy(frames[:, : NUM_JOINTS * 6].reshape(-1, NUM_JOINTS, 6))
        out[i, : lt + lc, : NUM_JOINTS * 6] = six.reshape(-1, NUM_JOINTS * 6)
        out[i, : lt + lc, NUM_JOINTS * 6:] = frames[:, NUM_JOINTS * 6:]
    return out
