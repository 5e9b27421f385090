"""The official MultiAct positional encodings, quirks included.

Fact (models/modules/transformer.py, `PositionalEncoding` and `LayeredPositionalEncoding`): the
classic sinusoid table is built with the FRAME index on the frequency axis and the CHANNEL index on
the position axis. For a window of F frames and C channels the value at frame t, channel c is

    pe[t, c] = sin(c * w_k)  if t is even,  cos(c * w_k)  if t is odd,   k = t // 2,
    w_k = exp(2k * (-ln(10000) / F))                                        (float32)

(the official code builds a (positions=C) x (d_model=F) table and transposes it). The decoder's
"layered" variant, indexed by the transition length i (0 <= i < 119, a hard-coded 119), keeps the
lower C//2 channels and, for frames t >= i, replaces the upper C//2 channels by the row t - i:
the upper half restarts counting where the action S_c begins.
"""

from __future__ import annotations

import math

import torch

LAYERED_TABLES = 119  # official: torch.zeros((119, d_model, max_len)) - transition length < 119


def sinusoid_table(frames: int, channels: int) -> torch.Tensor:
    """pe [frames, channels] float32, exactly as the official tables (frame = frequency axis)."""
    if frames % 2:
        raise ValueError(f"posenc: frames must be even (official tables use sin/cos pairs), got {frames}")
    position = torch.arange(0, channels, dtype=torch.float32).unsqueeze(1)  # [C, 1]
    div_term = torch.exp(torch.arange(0, frames, 2).float() * (-math.log(10000.0) / frames))  # [F/2]
    table = torch.zeros(channels, frames)
    table[:, 0::2] = torch.sin(position * div_term)
    table[:, 1::2] = torch.cos(position * div_term)
    return table.transpose(0, 1).contiguous()  # [F, C]


def layered_table(frames: int, channels: int) -> torch.Tensor:
    """The decoder buffer `pos_enc.pe` [119, frames, channels] (a persistent buffer in last.pkl)."""
    base = sinusoid_table(frames, channels)  # [F, C]
    half = channels // 2
    pe = base.unsqueeze(0).repeat(LAYERED_TABLES, 1, 1)  # [119, F, C]
    for i in range(LAYERED_TABLES):
        pe[i, i:, half:] = base[: frames - i, half:]
    return pe


def layered_encoding(trans_len: torch.Tensor, frames: int, channels: int) -> torch.Tensor:
    """In-graph equivalent of layered_table(frames, channels)[trans_len]: [B] int64 -> [B, F, C].

    Computed from the lengths with arange/where/gather, so no [119, F, C] table is shipped.
    """
    base = sinusoid_table(frames, channels)  # [F, C] (a constant)
    t = torch.arange(frames, dtype=torch.int64)  # [F]
    shifted = t.unsqueeze(0) - trans_len.unsqueeze(1)  # [B, F]
    restart = shifted >= 0  # frames at or after the start of S_c
    rows = torch.where(restart, shifted, t.unsqueeze(0).expand_as(shifted))  # [B, F]
    picked = base[rows]  # [B, F, C]
    upper = torch.arange(channels) >= channels // 2  # [C]
    plain = base.unsqueeze(0).expand_as(picked)  # [B, F, C]
    return torch.where(upper.view(1, 1, -1) & restart.unsqueeze(-1), picked, plain)
