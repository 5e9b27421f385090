"""Exact fast inference forms of a trained MACVAE and ACTOR (same weights, same outputs).

    python -m export fast-onnx --checkpoint runs/macvae/ckpt.pt --out public/models/macvae.onnx

Two exact reductions of the decoder, both valid on the contract's input domain (docs/contracts.md:
prev_len >= 1, prev_len + trans_len + curr_len <= W; lengths >= 1 for ACTOR):

1. Cross-attention over a two-vector memory. The MACVAE decoder memory is z_p repeated l_t times,
   then z_c repeated l_c times, padding masked. Softmax over identical keys with identical values is
   softmax over the distinct ones with log(count) added to their logits:
       sum_j e^{s_j} v_j / sum_j e^{s_j} = softmax([s_p + ln l_t, s_c + ln l_c]) . [v_p, v_c]
   (a zero count gets the mask value NEG, as a padded key). With only 2 keys per head the query and
   output projections fold into the keys and values too:
       s_{h,m}(x) = (W_q x + b_q)_h . k_{h,m} / sqrt(d_h) = x . (W_{q,h}^T k_{h,m}) / sqrt(d_h) + ...
       W_o y = sum_{h,m} a_{h,m} (W_{o,h} v_{h,m})
   so the layer costs two (L x D) @ (D x 2H) products instead of four (L x D) @ (D x D) ones plus
   L x W attention. The extra memory of prev_memory / label_memory (k S_p frame tokens, one label
   token) joins the distinct vectors with log count 0 (NEG where a frame before 0 is absent):
   M = 2 + k (+ 1) columns per head instead of 2. ACTOR's memory is ONE token: its cross-attention output is W_o v + b_o for every
   frame, computed once per sequence.
2. Only the generated frames. Output frames f >= n (n = trans_len + curr_len, or ACTOR's length)
   are zero, and no frame f < n depends on a later query: MACVAE's self-attention is causal with
   those keys padded, its output convolution causal; ACTOR's keys f >= length are padded. So the
   decoder runs on L = max_b n_b frames (a data-dependent length, a Slice in the ONNX graph), the
   postprocessor convolution on the L frames it keeps (plus its kernel's reach, with the original
   replicate padding at the window ends), and the result is zero-padded to W.

`FastMACVAE` / `FastActor` subclass the models and override `decode` only, so the state dict, the
prior, `sample` and `generate` are the originals'; `onnx_export.export` exports them unchanged.
"""

from __future__ import annotations

import argparse
import math
import os

import torch
import torch.nn.functional as F

from ..models import MACVAE, Actor, load_checkpoint
from ..models import layers as L

Tensor = torch.Tensor


def _generated_length(n: Tensor, window: int) -> int:
    """L = max(n) clamped to [1, window], as a (data-dependent) Python int for slicing."""
    m = int(n.max().clamp(min=1, max=window).item())
    torch._check(m >= 1)
    torch._check(m <= window)
    return m


def _ff(layer, x: Tensor) -> Tensor:
    return layer.norm3(x + layer.ff2(layer.act(layer.ff1(x))))


def folded_cross_attention(attn: L.Attention, x: Tensor, mem: Tensor, log_count: Tensor) -> Tensor:
    """Cross-attention of x (B, Lq, D) over a memory of M distinct vectors mem (B, M, D), vector m
    repeated exp(log_count[:, m]) times (NEG for absent). Equals attn(x, repeated memory, mask)."""
    b, lq, d = x.shape
    m = mem.shape[1]
    h = attn.h
    dh = d // h
    k, v = attn.kv(mem).reshape(b, m, 2, h, dh).permute(2, 0, 3, 1, 4)  # 2 x (B, H, M, dh)
    wq = attn.q.weight.reshape(h, dh, d)  # rows of W_q per head: (H, dh, D)
    scale = 1.0 / math.sqrt(dh)
    # logits s[b, l, h, m] = x[b, l] . (W_q,h^T k[b, h, m]) * scale + b_q,h . k[b, h, m] * scale
    qk = torch.einsum("hed,bhme->bdhm", wq, k).reshape(b, d, h * m) * scale  # (B, D, H*M)
    qb = torch.einsum("he,bhme->bhm", attn.q.bias.reshape(h, dh), k).reshape(b, 1, h * m) * scale
    logits = (torch.matmul(x, qk) + qb + log_count.repeat(1, h)[:, None, :]).reshape(b, lq, h, m)
    a = torch.softmax(logits, -1).reshape(b, lq, h * m)  # (B, Lq, H*M)
    wo = attn.out.weight.reshape(d, h, dh)  # columns of W_o per head
    u = torch.einsum("ohe,bhme->bhmo", wo, v).reshape(b, h * m, d)  # (B, H*M, D): W_o,h v_{h,m}
    return torch.matmul(a, u) + attn.out.bias


class _FastForm:
    """`of(model)`: the fast form of a trained model, same config, same weights, same train/eval mode."""

    @classmethod
    def of(cls, model):
        fast = cls(model.config)
        fast.load_state_dict(model.state_dict())
        return fast.train(model.training)


class FastMACVAE(_FastForm, MACVAE):
    """MACVAE with the exact fast decoder (module docstring). Build with `FastMACVAE.of(model)`."""

    def decode(self, prev: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
               z: Tensor, action: Tensor | None = None) -> Tensor:
        c = self.config
        b, w, fd = prev.shape
        n = trans_len + curr_len  # (B,)
        lg = _generated_length(n, w)
        f = L.frame_index(b, lg, prev.device)  # (B, L)
        z_p, z_c = z[:, 0], z[:, -1]
        mem = torch.stack((z_p, z_c), 1)  # (B, 2, D)
        counts = torch.stack((trans_len, n - trans_len), 1).to(torch.float32)  # (B, 2)
        log_count = torch.where(counts > 0, torch.log(counts.clamp(min=1.0)), torch.full_like(counts, L.NEG))
        anchor = self.anchor_frame(prev, prev_len)[:, None, :] if c.seam_offset else None  # (B, 1, 315)
        extra = self.extra_memory(prev, prev_len, action, anchor)
        if extra is not None:  # extra tokens appear once each: log count 0, or NEG where absent
            mem = torch.cat((mem, extra[0]), 1)  # (B, 2 + M, D)
            log_count = torch.cat((log_count, torch.where(extra[1], 0.0, L.NEG).to(log_count.dtype)), 1)
        queries = L.layered_encoding(lg, trans_len, c.d_model) if c.layered_pe else L.sinusoidal(f, c.d_model)
        valid = f < n[:, None]
        self_mask = L.padding_mask(valid, lg) + L.causal_mask(f)
        x = queries
        for layer in self.decoder.layers:
            x = layer.norm1(x + layer.self_attn(x, x, self_mask))
            x = layer.norm2(x + folded_cross_attention(layer.cross_attn, x, mem, log_count))
            x = _ff(layer, x)
        out = self.dec_out(self.decoder.norm(x))  # (B, L, 315) output time
        if c.seam_offset and not c.post_residual:
            out = out + anchor  # residual on the last S_p frame
        # postprocessor on output frames 0..L-1, i.e. window time prev_len + f, with its reach r:
        # seq_padded[t] = seq[clamp(t, 0, W-1)] (replicate), seq[t] = prev[t] (t < prev_len) or
        # out[min(t - prev_len, n-1)]; exact when prev_len + n <= W.
        k = self.post.conv.kernel_size[0]
        r = (k - 1) // 2
        u = torch.arange(-r, lg + r, device=prev.device)[None, :] + prev_len[:, None]  # (B, L+2r) window t
        t = u.clamp(min=0, max=w - 1)
        from_prev = torch.gather(prev - anchor if c.post_residual else prev, 1, t[..., None].expand(b, lg + 2 * r, fd))
        src = torch.minimum((t - prev_len[:, None]).clamp(min=0), (n[:, None] - 1).clamp(min=0)).clamp(max=lg - 1)
        from_out = torch.gather(out, 1, src[..., None].expand(b, lg + 2 * r, fd))
        seq = torch.where((t < prev_len[:, None])[..., None], from_prev, from_out)  # (B, L+2r, 315)
        smooth = self.post.conv(seq.transpose(1, 2)).transpose(1, 2)  # valid conv -> (B, L, 315)
        if c.post_residual:
            smooth = smooth + anchor
        motion = smooth * valid[..., None].to(smooth.dtype)
        return F.pad(motion, (0, 0, 0, w - lg))  # (B, W, 315)


class FastActor(_FastForm, Actor):
    """ACTOR with the exact fast decoder (module docstring). Build with `FastActor.of(model)`."""

    def decode(self, z: Tensor, action: Tensor, style: Tensor, length: Tensor) -> Tensor:
        c = self.config
        b = z.shape[0]
        w = c.window
        memory = self._with_style(z + self.action_bias(action), self.style_bias, style)[:, None]  # (B, 1, D)
        lg = _generated_length(length, w)
        f = L.frame_index(b, lg, z.device)
        valid = f < length[:, None]
        mask = L.padding_mask(valid, lg)
        x = L.sinusoidal(f, c.d_model)
        for layer in self.decoder.layers:
            x = layer.norm1(x + layer.self_attn(x, x, mask))
            ca = layer.cross_attn
            v = ca.kv(memory)[..., c.d_model:]  # softmax over one key is 1: output = W_o v + b_o
            x = layer.norm2(x + ca.out(v))
            x = _ff(layer, x)
        out = self.out(self.decoder.norm(x)) * valid[..., None].to(x.dtype)
        return F.pad(out, (0, 0, 0, w - lg))


def fast_model(model):
    """The fast equivalent of a MACVAE or Actor (same weights, eval mode kept)."""
    if isinstance(model, (FastMACVAE, FastActor)):
        return model
    if isinstance(model, MACVAE):
        return FastMACVAE.of(model)
    if isinstance(model, Actor):
        return FastActor.of(model)
    raise TypeError(f"fast_attention.fast_model: not a MACVAE or Actor: {type(model).__name__}")


def export_fast_onnx(checkpoint: str, out: str) -> str:
    """Load a checkpoint, export its fast form to ONNX (contract I/O), check parity with the plain
    model in PyTorch and onnxruntime (1e-4). Returns out."""
    from . import onnx_export
    model, _ = load_checkpoint(checkpoint)
    fast = fast_model(model).eval()
    onnx_export.export(fast, out)
    worst = 0.0
    for i, bsz in enumerate((1, 3)):
        ex = onnx_export.example_inputs(model, bsz, seed=100 + i)
        ref = onnx_export.run_torch(model, ex)
        worst = max(worst, float(abs(ref - onnx_export.run_onnx(out, ex)).max()))
    if worst > 1e-4:
        raise RuntimeError(f"fast_attention: {out} differs from the plain model by {worst}")
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export fast-onnx", description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    export_fast_onnx(args.checkpoint, args.out)
    print(f"{args.out}: {os.path.getsize(args.out)} bytes (fast form, parity with the plain model <= 1e-4)")
