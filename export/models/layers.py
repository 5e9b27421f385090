"""Shared building blocks of MACVAE and ACTOR: sinusoidal encodings, masks, Transformer stacks.

Everything here is computed from lengths inside the graph (no positional-encoding tables, no mask
buffers), so the ONNX export carries no large constants besides the weights.
Attention masks are additive float masks (0 = attend, NEG = blocked) of shape (B, 1, Lq, Lk); a row
that is fully blocked degrades to uniform attention instead of NaN.
"""

from __future__ import annotations

import math

import torch
import torch.nn as nn
import torch.nn.functional as F

Tensor = torch.Tensor

NEG = -1.0e9  # additive mask value for blocked keys


def sinusoidal(positions: Tensor, dim: int) -> Tensor:
    """Transformer sinusoidal encoding of float positions (B, L) -> (B, L, dim).

    Channel 2i = sin(pos * w_i), 2i+1 = cos(pos * w_i), w_i = 10000^(-2i/dim). dim must be even.
    """
    if dim % 2 != 0 or dim <= 0:
        raise ValueError(f"layers.sinusoidal: dim must be a positive even number, got {dim}")
    dtype = torch.get_default_dtype()  # float32 (float64 only in exactness tests)
    half = torch.arange(dim // 2, dtype=dtype, device=positions.device)  # (dim/2,)
    freq = torch.exp(half * (-2.0 * math.log(10000.0) / dim))  # (dim/2,)
    angle = positions.to(dtype)[..., None] * freq  # (B, L, dim/2)
    # interleave sin/cos: (B, L, dim/2, 2) -> (B, L, dim)
    return torch.stack((torch.sin(angle), torch.cos(angle)), -1).flatten(-2)


def frame_index(batch: int, length: int, device: torch.device | None = None) -> Tensor:
    """(B, L) int64 tensor whose row is 0..L-1 (built with arange so ONNX computes it)."""
    return torch.arange(length, device=device).unsqueeze(0).expand(batch, length)


def layered_encoding(length: int, split: Tensor, dim: int) -> Tensor:
    """MultiAct's "layered" query encoding for a window of `length` frames (B from split).

    The first dim/2 channels encode the frame index f counted from the window start; the other
    dim/2 channels encode f for f < split and f - split from frame `split` on (they restart where
    S_c begins, so the decoder knows where the transition ends). split (B,) int64 -> (B, length, dim).
    """
    if dim % 4 != 0:
        raise ValueError(f"layers.layered_encoding: dim must be a multiple of 4, got {dim}")
    f = frame_index(split.shape[0], length, split.device)  # (B, L)
    restarted = torch.where(f < split[:, None], f, f - split[:, None])  # (B, L)
    return torch.cat((sinusoidal(f, dim // 2), sinusoidal(restarted, dim // 2)), -1)


def padding_mask(valid: Tensor, queries: int) -> Tensor:
    """Key padding: valid (B, Lk) bool -> additive (B, 1, queries, Lk)."""
    blocked = torch.where(valid, 0.0, NEG).to(torch.get_default_dtype())  # (B, Lk)
    return blocked[:, None, None, :].expand(-1, 1, queries, -1)


def causal_mask(f: Tensor) -> Tensor:
    """Additive (B, 1, L, L) mask from frame indices f (B, L): query i sees keys j <= i.

    Built from the batch-shaped index so an exporter cannot fold it into an (L, L) constant."""
    return torch.where(f[:, None, :] <= f[:, :, None], 0.0, NEG).to(torch.get_default_dtype())[:, None]


def _activation(name: str):
    if name == "gelu":
        return F.gelu
    if name == "relu":
        return F.relu
    raise ValueError(f"layers: unknown activation {name!r} (use 'gelu' or 'relu')")


class Attention(nn.Module):
    """Multi-head attention with an additive mask; batch first."""

    def __init__(self, d_model: int, n_heads: int, dropout: float):
        super().__init__()
        if d_model % n_heads != 0:
            raise ValueError(f"layers.Attention: d_model {d_model} is not divisible by n_heads {n_heads}")
        self.h = n_heads
        self.q = nn.Linear(d_model, d_model)
        self.kv = nn.Linear(d_model, 2 * d_model)
        self.out = nn.Linear(d_model, d_model)
        self.dropout = dropout

    def forward(self, x: Tensor, memory: Tensor, mask: Tensor | None) -> Tensor:
        b, lq, d = x.shape
        lk = memory.shape[1]
        # (B, L, D) -> (B, H, L, D/H)
        q = self.q(x).reshape(b, lq, self.h, d // self.h).transpose(1, 2)
        k, v = self.kv(memory).reshape(b, lk, 2, self.h, d // self.h).permute(2, 0, 3, 1, 4)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask,
                                           dropout_p=self.dropout if self.training else 0.0)
        return self.out(y.transpose(1, 2).reshape(b, lq, d))  # (B, H, Lq, D/H) -> (B, Lq, D)


class EncoderLayer(nn.Module):
    """Post-norm Transformer encoder layer (as torch.nn.TransformerEncoderLayer, norm_first=False)."""

    def __init__(self, d_model: int, n_heads: int, ff: int, dropout: float, activation: str):
        super().__init__()
        self.attn = Attention(d_model, n_heads, dropout)
        self.ff1, self.ff2 = nn.Linear(d_model, ff), nn.Linear(ff, d_model)
        self.norm1, self.norm2 = nn.LayerNorm(d_model), nn.LayerNorm(d_model)
        self.drop = nn.Dropout(dropout)
        self.act = _activation(activation)

    def forward(self, x: Tensor, mask: Tensor | None) -> Tensor:
        x = self.norm1(x + self.drop(self.attn(x, x, mask)))
        return self.norm2(x + self.drop(self.ff2(self.drop(self.act(self.ff1(x))))))


class DecoderLayer(nn.Module):
    """Post-norm Transformer decoder layer: self-attention, cross-attention, feed-forward."""

    def __init__(self, d_model: int, n_heads: int, ff: int, dropout: float, activation: str):
        super().__init__()
        self.self_attn = Attention(d_model, n_heads, dropout)
        self.cross_attn = Attention(d_model, n_heads, dropout)
        self.ff1, self.ff2 = nn.Linear(d_model, ff), nn.Linear(ff, d_model)
        self.norm1, self.norm2, self.norm3 = (nn.LayerNorm(d_model) for _ in range(3))
        self.drop = nn.Dropout(dropout)
        self.act = _activation(activation)

    def forward(self, x: Tensor, memory: Tensor, self_mask: Tensor | None,
                cross_mask: Tensor | None) -> Tensor:
        x = self.norm1(x + self.drop(self.self_attn(x, x, self_mask)))
        x = self.norm2(x + self.drop(self.cross_attn(x, memory, cross_mask)))
        return self.norm3(x + self.drop(self.ff2(self.drop(self.act(self.ff1(x))))))


class Encoder(nn.Module):
    """Stack of encoder layers plus a final LayerNorm."""

    def __init__(self, layers: int, d_model: int, n_heads: int, ff: int, dropout: float, activation: str):
        super().__init__()
        self.layers = nn.ModuleList(EncoderLayer(d_model, n_heads, ff, dropout, activation)
                                    for _ in range(layers))
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: Tensor, mask: Tensor | None) -> Tensor:
        for layer in self.layers:
            x = layer(x, mask)
        return self.norm(x)


class Decoder(nn.Module):
    """Stack of decoder layers plus a final LayerNorm."""

    def __init__(self, layers: int, d_model: int, n_heads: int, ff: int, dropout: float, activation: str):
        super().__init__()
        self.layers = nn.ModuleList(DecoderLayer(d_model, n_heads, ff, dropout, activation)
                                    for _ in range(layers))
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: Tensor, memory: Tensor, self_mask: Tensor | None,
                cross_mask: Tensor | None) -> Tensor:
        for layer in self.layers:
            x = layer(x, memory, self_mask, cross_mask)
        return self.norm(x)


class TemporalConv(nn.Module):
    """Convolution over time, kernel k frames x all channels, with replicate padding.

    causal=True pads k-1 frames at the start (output frame t sees frames t-k+1..t, as the official
    decoder's post-convolution); otherwise (k-1)/2 frames on each side (k odd). (B, L, Cin) -> (B, L, Cout).
    groups=C_in=C_out: one k-tap filter per channel (depthwise).
    """

    def __init__(self, c_in: int, c_out: int, kernel: int, causal: bool, groups: int = 1):
        super().__init__()
        if kernel < 1 or (not causal and kernel % 2 == 0):
            raise ValueError(f"layers.TemporalConv: kernel must be >= 1 (odd unless causal), got {kernel}")
        self.pad = (kernel - 1, 0) if causal else ((kernel - 1) // 2, (kernel - 1) // 2)
        self.conv = nn.Conv1d(c_in, c_out, kernel, groups=groups)

    def forward(self, x: Tensor) -> Tensor:
        y = x.transpose(1, 2)  # (B, L, C) -> (B, C, L)
        if self.pad != (0, 0):
            y = F.pad(y, self.pad, mode="replicate")
        return self.conv(y).transpose(1, 2)  # (B, Cout, L) -> (B, L, Cout)


def masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    """Mean of x (B, L, D) over frames where mask (B, L) is true -> (B, D); empty masks give 0."""
    m = mask.to(x.dtype)[..., None]  # (B, L, 1)
    return (x * m).sum(1) / m.sum(1).clamp(min=1.0)


def reparameterize(mu: Tensor, logvar: Tensor, eps: Tensor) -> Tensor:
    """z = mu + exp(logvar / 2) * eps."""
    return mu + torch.exp(0.5 * logvar) * eps


def check_lengths(module: str, window: int, **lengths: Tensor) -> None:
    """Raise ValueError naming the module and value if a length tensor is not int (B,) in [0, window]."""
    for name, t in lengths.items():
        if not isinstance(t, torch.Tensor) or t.dim() != 1 or t.is_floating_point():
            raise ValueError(f"{module}: {name} must be an integer tensor of shape (B,), got "
                             f"{getattr(t, 'dtype', type(t).__name__)} {tuple(getattr(t, 'shape', ()))}")
        if t.numel() and (int(t.min()) < 0 or int(t.max()) > window):
            raise ValueError(f"{module}: {name} must lie in [0, {window}], got {t.tolist()}")
