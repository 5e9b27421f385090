"""The exact fast form of the official step (same weights, same outputs as wrapper.MacvaeWrapper).

The plain wrapper runs the official decoder on the whole 120-frame window with a 120-token memory.
Two reductions keep every output frame (docs/official.md, "Fast form"), on the contract's input
domain (4 <= prev_len, 1 <= curr_len, prev_len + trans_len + curr_len <= 120):

1. Cross-attention over a two-vector memory. The memory is z_p repeated l_t times, then z_c
   repeated l_c times, the rest key-padded. Softmax over identical keys with identical values is a
   softmax over the two distinct ones with log(count) added to their logits (NEG for a zero count);
   with two keys per head, W_q folds into the keys and W_o into the values:
       s_{h,m}(x) = x . (W_{q,h}^T k_{h,m}) / sqrt(d_h) + b_{q,h} . k_{h,m} / sqrt(d_h)
       out(x)     = sum_{h,m} softmax_m(s_{h,m} + ln n_m) (W_{o,h} v_{h,m}) + b_o
   so each layer's cross-attention costs an (L x d) @ (d x 2H) and an (L x 2H) @ (2H x d) product.
2. Only the generated frames. Output frames f >= n = l_t + l_c are zero, and no frame f < n depends
   on a later decoder query: self-attention is causal with the keys f >= n padded, the decoder's
   output convolution looks 4 frames back only. So the decoder runs on L = max_b n_b frames (a
   data-dependent length: a Slice in the graph). The postprocessor convolution (5 frames, centred)
   runs on window frames [prev_len - 2, prev_len + L + 2): S_p's last two frames (6D via the
   official axis-angle input), the decoder frames, the identity tail after them, replicate-padded at
   the window end as the official window is. The axis-angle input is computed for S_p's last
   K = 4 frames only: they are all PrevNet reads and all the postprocessor reaches.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from export.official import posenc, rotation
from export.official.replica import CONV_TIME, NUM_JOINTS, time_conv
from export.official.wrapper import MacvaeWrapper, gather_frames

NEG = -1e9  # logit of an absent key: exp underflows to exactly 0 beside any real logit


def generated_length(n: torch.Tensor, window: int) -> int:
    """L = max(n) clamped to [1, window], as a (data-dependent) Python int for slicing."""
    m = int(n.max().clamp(min=1, max=window).item())
    torch._check(m >= 1)
    torch._check(m <= window)
    return m


def self_attention(mha: nn.MultiheadAttention, x: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
    """nn.MultiheadAttention(x, x, x) with an additive mask bias [B, 1, L, L]; x [B, L, d]."""
    b, lq, d = x.shape
    h = mha.num_heads
    dh = d // h
    qkv = F.linear(x, mha.in_proj_weight, mha.in_proj_bias).reshape(b, lq, 3, h, dh).permute(2, 0, 3, 1, 4)
    q, k, v = qkv[0], qkv[1], qkv[2]  # [B, H, L, dh] each
    a = torch.softmax(torch.matmul(q, k.transpose(-1, -2)) * (1.0 / math.sqrt(dh)) + bias, dim=-1)  # [B, H, L, L]
    y = torch.matmul(a, v).transpose(1, 2).reshape(b, lq, d)  # [B, L, d]
    return mha.out_proj(y)


class FoldedCross(nn.Module):
    """The weights of one nn.MultiheadAttention cross-attention laid out per head for the fold (taken
    apart once here, so the graph holds them as constants and multiplies them as batched MatMuls)."""

    def __init__(self, mha: nn.MultiheadAttention):
        super().__init__()
        d = mha.embed_dim
        h = mha.num_heads
        dh = d // h
        w_q, w_k, w_v = mha.in_proj_weight.detach().chunk(3, dim=0)  # [d, d] each
        b_q, b_k, b_v = mha.in_proj_bias.detach().chunk(3, dim=0)
        self.h, self.dh = h, dh
        self.register_buffer("w_qt", w_q.reshape(h, dh, d).transpose(1, 2).contiguous())  # [H, d, dh]: W_q,h^T
        self.register_buffer("b_q", b_q.reshape(h, 1, dh).clone())  # [H, 1, dh]
        self.register_buffer("w_kv", torch.cat((w_k, w_v), dim=0).clone())  # [2d, d]
        self.register_buffer("b_kv", torch.cat((b_k, b_v), dim=0).clone())
        self.register_buffer("w_ot", mha.out_proj.weight.detach().reshape(d, h, dh).permute(1, 2, 0).contiguous())  # [H, dh, d]
        self.register_buffer("b_o", mha.out_proj.bias.detach().clone())


def folded_cross_attention(fc: FoldedCross, x: torch.Tensor, mem: torch.Tensor, log_count: torch.Tensor) -> torch.Tensor:
    """Cross-attention of x [B, L, d] over M distinct memory vectors mem [B, M, d], vector m repeated
    exp(log_count[:, m]) times (NEG = absent). Equals the mha(x, repeated memory, key padding) that
    fc was taken from."""
    b, lq, d = x.shape
    m = mem.shape[1]
    h, dh = fc.h, fc.dh
    kv = F.linear(mem, fc.w_kv, fc.b_kv).reshape(b, m, 2, h, dh).permute(2, 0, 3, 1, 4)  # [2, B, H, M, dh]
    k, v = kv[0], kv[1]  # [B, H, M, dh]
    scale = 1.0 / math.sqrt(dh)
    # logits s[b, l, h, m] = x[b, l] . (W_q,h^T k[b, h, m]) * scale + b_q,h . k[b, h, m] * scale
    qk = torch.matmul(fc.w_qt, k.transpose(-1, -2)) * scale  # [B, H, d, M]
    qk = qk.permute(0, 2, 1, 3).reshape(b, d, h * m)  # [B, d, H*M]
    qb = torch.matmul(fc.b_q, k.transpose(-1, -2)).reshape(b, 1, h * m) * scale  # [B, 1, H*M]
    logits = (torch.matmul(x, qk) + qb + log_count.repeat(1, h)[:, None, :]).reshape(b, lq, h, m)
    a = torch.softmax(logits, dim=-1).reshape(b, lq, h * m)  # [B, L, H*M]
    u = torch.matmul(v, fc.w_ot).reshape(b, h * m, d)  # [B, H*M, d]: W_o,h v_{h,m}
    return torch.matmul(a, u) + fc.b_o


class FastMacvaeWrapper(MacvaeWrapper):
    """MacvaeWrapper with the exact fast decoder and postprocessor (module docstring)."""

    def __init__(self, cvae, label_ids: list[int]):
        super().__init__(cvae, label_ids)
        self.layers = cvae.decoder.decoder.layers
        self.cross = nn.ModuleList(FoldedCross(layer.multihead_attn) for layer in self.layers)
        self.final_norm = cvae.decoder.decoder.norm
        # the tail frame of the official window: 6D of a zero axis-angle (identity), zero translation
        ident = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(torch.zeros(NUM_JOINTS, 3)))
        self.register_buffer("tail_frame", torch.cat((ident.reshape(-1), torch.zeros(3))))  # [315]

    def forward(self, prev, prev_len, trans_len, curr_len, action, style, z_p, z_c):
        b, w, k = prev.shape[0], self.window, self.k
        # 1. official input (axis-angle) of S_p's last K frames only
        s1_index = prev_len.unsqueeze(1) - k + torch.arange(k).unsqueeze(0)  # [B, K]
        last = gather_frames(prev, s1_index)  # [B, K, 315]
        mats = rotation.rot6d_rows_to_matrix(last[..., : NUM_JOINTS * 6].reshape(b, k, NUM_JOINTS, 6))
        aa = rotation.matrix_to_axis_angle(mats)  # [B, K, 52, 3]
        trans = last[..., NUM_JOINTS * 6:]  # [B, K, 3]
        s1_end = torch.cat((aa.reshape(b, k, NUM_JOINTS * 3), trans), dim=2).reshape(b, -1)  # [B, K*159]
        # 2. PrevNet / CurrNet and the reparameterisation (as the plain wrapper)
        tr_row = torch.full_like(action, self.num_labels)
        mu_p = self.mean_rows[tr_row] + self.pre_coder1(s1_end)  # [B, d]
        logvar_p = self.logvar_rows[tr_row] + self.pre_coder2(s1_end)
        zp = z_p * torch.exp(0.5 * logvar_p) + mu_p  # [B, d]
        zc = z_c * torch.exp(0.5 * self.logvar_rows[action]) + self.mean_rows[action]
        # 3. decoder on the L generated frames
        n = trans_len + curr_len  # [B]
        lg = generated_length(n, w)
        f = torch.arange(lg, dtype=torch.int64).unsqueeze(0)  # [1, L]
        valid = f < n.unsqueeze(1)  # [B, L]
        causal = f.transpose(0, 1) >= f  # [L, L]: query i sees keys j <= i
        allowed = causal.unsqueeze(0) & valid.unsqueeze(1)  # [B, L, L]
        bias = torch.where(allowed, 0.0, NEG).unsqueeze(1)  # [B, 1, L, L]
        counts = torch.stack((trans_len, curr_len), dim=1).to(zp.dtype)  # [B, 2]
        log_count = torch.where(counts > 0, torch.log(counts.clamp(min=1.0)), torch.full_like(counts, NEG))
        mem = torch.stack((zp, zc), dim=1)  # [B, 2, d]
        x = posenc.layered_encoding(trans_len, w, self.d)[:, :lg]  # [B, L, d]
        for layer, cross in zip(self.layers, self.cross):  # nn.TransformerDecoderLayer, post-norm
            x = layer.norm1(x + self_attention(layer.self_attn, x, bias))
            x = layer.norm2(x + folded_cross_attention(cross, x, mem, log_count))
            x = layer.norm3(x + layer.linear2(layer.activation(layer.linear1(x))))
        x = self.final_norm(x)
        pad = CONV_TIME - 1
        dec = time_conv(self.post_conv, torch.cat((x[:, :1].expand(-1, pad, -1), x), dim=1))  # [B, L, 315]
        # 4. postprocessor on window frames prev_len + [-2, L + 2), clamped to the window (replicate)
        r = (CONV_TIME - 1) // 2
        u = prev_len.unsqueeze(1) + torch.arange(-r, lg + r, dtype=torch.int64).unsqueeze(0)  # [B, L+4]
        t = u.clamp(min=0, max=w - 1)
        rel = t - prev_len.unsqueeze(1)  # [B, L+4]
        s1_6d = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(aa)).reshape(b, k, NUM_JOINTS * 6)
        from_input = gather_frames(torch.cat((s1_6d, trans), dim=2), rel + k)  # S_p frame t = K index rel + K
        from_dec = gather_frames(dec, rel)
        tail = self.tail_frame.view(1, 1, -1).expand(b, lg + 2 * r, -1)
        seq = torch.where((rel < 0).unsqueeze(-1), from_input,
                          torch.where((rel < n.unsqueeze(1)).unsqueeze(-1), from_dec, tail))  # [B, L+4, 315]
        out = time_conv(self.post, seq)  # [B, L, 315]
        # 5. official 6D (columns) -> ours (rows); zero after n; pad to W
        rot = rotation.official_rot6d_to_matrix(out[..., : NUM_JOINTS * 6].reshape(b, lg, NUM_JOINTS, 6))
        motion = torch.cat((rotation.matrix_to_rot6d_rows(rot).reshape(b, lg, NUM_JOINTS * 6), out[..., -3:]), dim=2)
        motion = motion * valid.unsqueeze(-1).to(motion.dtype)
        motion = motion + 0.0 * style.to(motion.dtype).view(-1, 1, 1)  # style: accepted, ignored
        return F.pad(motion, (0, 0, 0, w - lg))  # [B, W, 315]
