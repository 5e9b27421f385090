"""The official generation batch, built as main/generator.py (generate_long_term) builds it.

For one recurrent step with frame_length = [l_p, l_t, l_c] (previous motion, transition, action)
and labels = [prev_label, transition_id, label], over a window of W frames:
- subaction_mask: 0 on [0, l_p), 1 on the transition, 2 on the action, and 0 again after the end
  (the generator's masks start as zeros; the tail is NOT -1 in generation);
- output_mask (decoder time, starting at the transition): 1 on [0, l_t), 2 on [l_t, l_t + l_c), 0 after;
- S1_end_mask: 1 on the last S1_end_len frames of the previous motion;
- valid_mask: 1 on [0, l_p + l_t + l_c);
- smpl_param / smpl_trans: the previous motion on [0, l_p), zero elsewhere.
"""

from __future__ import annotations

import torch


def generation_batch(
    prev_param: torch.Tensor,
    prev_trans: torch.Tensor,
    lengths: torch.Tensor,
    label_ids: torch.Tensor,
    prev_label_ids: torch.Tensor | None = None,
    transition_id: int = 4,
    s1_end_len: int = 4,
) -> dict:
    """prev_param [B, W, 156] axis-angle, prev_trans [B, W, 3] (valid on [0, l_p)),
    lengths [B, 3] int (l_p, l_t, l_c), label_ids [B] official ids -> the official input dict."""
    b, w = prev_param.shape[:2]
    if prev_label_ids is None:
        prev_label_ids = label_ids
    keys = ("smpl_param", "smpl_trans", "label_mask", "labels", "frame_length", "S1_end_mask",
            "valid_mask", "subaction_mask", "output_mask")
    out: dict[str, list] = {k: [] for k in keys}
    for i in range(b):
        lp, lt, lc = (int(v) for v in lengths[i])
        if lp < s1_end_len or lt < 0 or lc < 1 or lp + lt + lc > w:
            raise ValueError(f"masks: lengths (prev {lp}, transition {lt}, action {lc}) do not fit a "
                             f"{w}-frame window with prev >= {s1_end_len}, action >= 1")
        labels = [int(prev_label_ids[i]), transition_id, int(label_ids[i])]
        subaction = torch.zeros(w, dtype=torch.int64)
        label_mask = torch.zeros(w, dtype=torch.int64)
        cur = 0
        for no, (length, lab) in enumerate(zip((lp, lt, lc), labels)):
            subaction[cur:cur + length] = no
            label_mask[cur:cur + length] = lab
            cur += length
        output = torch.zeros(w, dtype=torch.int64)
        output[:lt] = 1
        output[lt:lt + lc] = 2
        valid = torch.zeros(w)
        valid[: lp + lt + lc] = 1
        s1_end = torch.zeros(w, dtype=torch.int64)
        s1_end[lp - s1_end_len: lp] = 1
        param = prev_param[i].clone()
        trans = prev_trans[i].clone()
        param[subaction != 0] = 0  # the generator zeroes everything but S_p ...
        trans[subaction != 0] = 0
        param[valid == 0] = 0  # ... and the invalid tail
        trans[valid == 0] = 0
        for key, value in zip(keys, (param, trans, label_mask, torch.tensor(labels), torch.tensor([lp, lt, lc]),
                                     s1_end, valid, subaction, output)):
            out[key].append(value)
    return {k: torch.stack(v) for k, v in out.items()}
