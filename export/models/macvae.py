"""MACVAE (MultiAct, AAAI 2023): transition + next action from the end of the previous motion.

Window layout (W frames, window time t): [S_p (l_p) | T (l_t) | S_c (l_c) | padding], l_p+l_t+l_c <= W.
Output time f (the model's output, f = t - l_p): [T (l_t) | S_c (l_c) | zeros].

- Encoder (training only): per frame [pose (315), action embedding (D) (, style embedding (D))]
  -> linear -> + sinusoid -> Transformer encoder -> temporal conv heads -> mean over the T frames and
  over the S_c frames -> posterior mu/logvar of z_p (transition) and z_c (action).
- PrevNet (prior of z_p): the last k frames of S_p (k = prevnet_frames, or the whole window
  right-aligned for "all"), flattened -> linear mu, linear logvar, plus a learnable transition token.
- CurrNet (prior of z_c): learnable mu/logvar tokens per label (plus per style with use_style).
- shared_latent: one latent for [T, S_c]: posterior = mean over both, prior = PrevNet + CurrNet.
- Decoder: memory = z_p for f < l_t, z_c for l_t <= f < l_t+l_c (key padding beyond); queries = the
  layered sinusoidal encoding; causal Transformer decoder; causal temporal conv to 315. With
  seam_offset the conv's output is a residual added to the last S_p frame (the canonical anchor), so a
  zero residual continues exactly where S_p ends. Extra memory every query sees (issue #15):
  prev_memory = k tokens of the last k S_p frames (residuals on the anchor with seam_offset, through a
  linear map, plus a learned position), so the decoder reads the previous motion's velocity and phase
  itself rather than only through PrevNet's latent; label_memory = one embedding of the action label,
  a noise-free label input (the prior decode otherwise sees the label only through CurrNet's sample).
- Postprocessor: one conv (kernel 5 frames x 315) over [S_p, T~, S_c~, last frame repeated] in
  window time; the S_p part is dropped from the output. With post_residual (needs seam_offset) it is
  one 5-tap filter per channel over the residuals [S_p - anchor, T~ - anchor, ...], and the anchor is
  added after it. The full 315x315 conv let decoder and postprocessor agree on a private basis: the
  issue #15 runs' decoder emitted a near-constant residual of mean |0.32| per channel (the targets':
  0.011) that the conv mapped back, except at the seam, where the conv also sees the real S_p frames:
  a 39 cm step before the conv, 6-8 cm after it, and a frozen motion behind it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Union

import torch
import torch.nn as nn

from . import layers as L
from ..geometry.rotations import rot6d_to_matrix
from .config import ModelConfig

Tensor = torch.Tensor

CANONS = ("face_front", "face_front_xy", "zero")


@dataclass
class MACVAEConfig(ModelConfig):
    """Everything that rebuilds a MACVAE; saved inside every checkpoint."""
    conv_kernel: int = 5         # encoder head / decoder post-conv kernel (frames)
    post_kernel: int = 5         # postprocessor kernel (frames)
    layered_pe: bool = True
    prevnet_frames: Union[int, str] = 4   # 4 | "all"
    shared_latent: bool = False
    canon: str = "face_front"    # "face_front" | "face_front_xy" (height kept) | "zero": how training/generation canonicalize
    # issue #15 flags (defaults = the behaviour before them, so older checkpoints and manifests load as they were;
    # the train command's defaults are the measured choices, docs in export/training/train.py)
    seam_offset: bool = False    # decode [T, S_c] as residuals on the last S_p frame (a structural seam)
    post_residual: bool = False  # postprocessor: per-channel smoothing of the residuals (needs seam_offset)
    prior_loss: bool = False     # training also decodes from a PRIOR sample: reconstruction + seam terms on it
    foot_contact: bool = False   # training: foot velocity ~ 0 where the real foot is planted
    accel_matched: bool = False  # training: acceleration L1 against the real one in m/s^2 (not the official m/frame^2 smoothness)
    kl_ramp: bool = False        # training: KL weight ramps from WEIGHTS.kl to WEIGHTS.kl_final (losses.kl_weight)
    prev_memory: int = 0         # decoder cross-attention also sees the last k S_p frames (residuals on the anchor)
    prev_memory_gain: float = 1.0  # the residuals are scaled by this before their linear map (train: 25)
    label_memory: bool = False   # decoder cross-attention also sees a token of the action label (noise-free)
    logvar_init: float = 0.0     # start of every latent log-variance (posterior head, PrevNet, CurrNet); train: -4
    posterior_noise: float = 1.0  # training: scale of the posterior sample's noise (0 = decode the posterior mean)
    kind: str = field(default="macvae", init=False)

    D_MODEL_MULTIPLE: ClassVar[int] = 4  # the layered encoding: two halves of sinusoid pairs

    def problem(self) -> str | None:
        bad = super().problem()
        if bad:
            return bad
        if self.post_residual and not self.seam_offset:
            return "post_residual needs seam_offset (it smooths residuals on the last S_p frame)"
        if self.canon not in CANONS:
            return f"canon must be one of {CANONS}, got {self.canon!r}"
        if not self.posterior_noise >= 0:
            return f"posterior_noise must be >= 0, got {self.posterior_noise!r}"
        if not 0 <= self.prev_memory < self.window:
            return f"prev_memory must be an int in [0, window), got {self.prev_memory!r}"
        if not (self.prevnet_frames == "all" or (isinstance(self.prevnet_frames, int)
                                                 and 1 <= self.prevnet_frames < self.window)):
            return f"prevnet_frames must be 'all' or an int in [1, window), got {self.prevnet_frames!r}"
        return None

    @property
    def prevnet_len(self) -> int:
        return self.window if self.prevnet_frames == "all" else int(self.prevnet_frames)


class MACVAE(nn.Module):
    def __init__(self, config: MACVAEConfig):
        super().__init__()
        c = self.config = config
        d, nl = c.d_model, len(c.labels)
        # encoder (posterior)
        self.enc_action = nn.Embedding(nl + 1, d)   # row nl = "transition"
        self.enc_style = nn.Embedding(len(c.styles), d) if c.use_style else None
        self.enc_in = nn.Linear(c.frame_dim + d * (2 if c.use_style else 1), d)
        self.encoder = L.Encoder(c.enc_layers, d, c.n_heads, c.ff, c.dropout, c.activation)
        self.enc_mu_conv = L.TemporalConv(d, d, c.conv_kernel, causal=False)
        self.enc_lv_conv = L.TemporalConv(d, d, c.conv_kernel, causal=False)
        self.enc_mu = nn.Linear(d, d)
        self.enc_lv = nn.Linear(d, d)
        # PrevNet (prior of z_p)
        self.prev_mu = nn.Linear(c.prevnet_len * c.frame_dim, d)
        self.prev_lv = nn.Linear(c.prevnet_len * c.frame_dim, d)
        self.transition_mu = nn.Parameter(torch.zeros(d))
        self.transition_lv = nn.Parameter(torch.zeros(d))
        # CurrNet (prior of z_c)
        self.curr_mu = nn.Embedding(nl, d)
        self.curr_lv = nn.Embedding(nl, d)
        self.style_mu = nn.Embedding(len(c.styles), d) if c.use_style else None
        self.style_lv = nn.Embedding(len(c.styles), d) if c.use_style else None
        for emb in (self.curr_lv, self.style_lv):
            if emb is not None:
                nn.init.zeros_(emb.weight)
        # logvar_init (issue #15): at 0 every latent starts with sigma 1 against posterior means that
        # differ by ~0.1 across windows, so z is noise to the decoder, which learns to hold the anchor
        # (the L1 median); a trained run (macvae17) sat there: pose L1 0.0341 on training windows vs
        # 0.0356 for a zero residual. At -4 (sigma 0.14) the latent carries the window from step 1.
        with torch.no_grad():
            self.enc_lv.bias.fill_(c.logvar_init)
            self.transition_lv.fill_(c.logvar_init)
            self.curr_lv.weight.fill_(c.logvar_init)
        # decoder
        self.decoder = L.Decoder(c.dec_layers, d, c.n_heads, c.ff, c.dropout, c.activation)
        self.dec_out = L.TemporalConv(d, c.frame_dim, c.conv_kernel, causal=True)
        # extra decoder memory (issue #15): the last k S_p frames and a label token, seen by every query
        self.mem_prev = nn.Linear(c.frame_dim, d) if c.prev_memory else None
        self.mem_prev_pos = nn.Parameter(0.02 * torch.randn(c.prev_memory, d)) if c.prev_memory else None
        self.mem_label = nn.Embedding(nl, d) if c.label_memory else None
        # postprocessor: starts as the identity (centre tap = I), learns the seam smoothing
        fd, k = c.frame_dim, c.post_kernel
        self.post = L.TemporalConv(fd, fd, k, causal=False, groups=fd if c.post_residual else 1)
        with torch.no_grad():
            self.post.conv.weight.zero_()
            self.post.conv.bias.zero_()
            if c.post_residual:
                self.post.conv.weight[:, 0, k // 2] = 1.0  # (315, 1, k): one filter per channel
            else:
                self.post.conv.weight[:, :, k // 2] = torch.eye(fd)

    # ----- pieces -------------------------------------------------------------------------------
    def posterior(self, window: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
                  prev_action: Tensor, action: Tensor, style: Tensor) -> tuple[Tensor, Tensor]:
        """Encoder: window (B, W, 315) -> mu, logvar (B, K, D), K = 2 (z_p, z_c) or 1 if shared."""
        c = self.config
        b, w, _ = window.shape
        f = L.frame_index(b, w, window.device)  # (B, W)
        end_p, end_t = prev_len[:, None], (prev_len + trans_len)[:, None]
        end_c = end_t + curr_len[:, None]
        trans_id = torch.full_like(action, len(c.labels))
        frame_label = torch.where(f < end_p, prev_action[:, None],
                                  torch.where(f < end_t, trans_id[:, None], action[:, None]))  # (B, W)
        parts = [window, self.enc_action(frame_label)]
        if self.enc_style is not None:
            parts.append(self.enc_style(style)[:, None, :].expand(b, w, -1))
        h = self.enc_in(torch.cat(parts, -1)) + L.sinusoidal(f, c.d_model)  # (B, W, D)
        h = self.encoder(h, L.padding_mask(f < end_c, w))
        mu_f = self.enc_mu(torch.nn.functional.gelu(self.enc_mu_conv(h)))  # (B, W, D)
        lv_f = self.enc_lv(torch.nn.functional.gelu(self.enc_lv_conv(h)))
        in_t = (f >= end_p) & (f < end_t)
        in_c = (f >= end_t) & (f < end_c)
        if c.shared_latent:
            groups = [in_t | in_c]
        else:
            groups = [in_t, in_c]
        mu = torch.stack([L.masked_mean(mu_f, g) for g in groups], 1)  # (B, K, D)
        lv = torch.stack([L.masked_mean(lv_f, g) for g in groups], 1)
        return mu, lv

    def prevnet_frames(self, prev: Tensor, prev_len: Tensor) -> Tensor:
        """The PrevNet input: the k frames ending at prev_len-1, zero before frame 0 -> (B, k*315)."""
        b, w, fd = prev.shape
        k = self.config.prevnet_len
        idx = prev_len[:, None] - k + torch.arange(k, device=prev.device)[None, :]  # (B, k)
        picked = torch.gather(prev, 1, idx.clamp(min=0, max=w - 1)[..., None].expand(b, k, fd))  # (B, k, 315)
        picked = picked * (idx >= 0)[..., None].to(prev.dtype)
        return picked.reshape(b, k * fd)  # (B, k, 315) -> (B, k*315)

    @staticmethod
    def anchor_frame(prev: Tensor, prev_len: Tensor) -> Tensor:
        """The last S_p frame prev[b, prev_len[b] - 1] -> (B, 315), its 52 6D rotations made orthonormal
        (Gram-Schmidt): real frames already are, but a recurrent rollout feeds back generated 6D, and
        residuals on raw 6D drifted until Gram-Schmidt failed (NaN after 16-19 steps)."""
        b, _, fd = prev.shape
        idx = (prev_len - 1).clamp(min=0)[:, None, None].expand(b, 1, fd)  # (B, 1, 315)
        a = torch.gather(prev, 1, idx)[:, 0]
        d6 = a[:, :312].reshape(b, 52, 6)  # (B, 312) -> (B, 52, 6)
        rows = rot6d_to_matrix(d6)[..., :2, :].reshape(b, 312)  # (B, 52, 2, 3) -> (B, 312)
        return torch.cat((rows, a[:, 312:]), 1)

    def extra_memory(self, prev: Tensor, prev_len: Tensor, action: Tensor | None,
                     anchor: Tensor | None) -> tuple[Tensor, Tensor] | None:
        """The decoder memory beside z (prev_memory, label_memory): tokens (B, M, D) and valid (B, M) bool,
        or None without those flags. Prev tokens: frame prev_len-k+j (j = 0..k-1) as a residual on the
        anchor (seam_offset) through a linear map, plus a learned position j; absent (before frame 0)
        = not valid. Label token: an embedding of `action`."""
        c = self.config
        if not c.prev_memory and not c.label_memory:
            return None
        b, w, fd = prev.shape
        toks, valid = [], []
        if c.prev_memory:
            k = c.prev_memory
            idx = prev_len[:, None] - k + torch.arange(k, device=prev.device)[None, :]  # (B, k)
            frames = torch.gather(prev, 1, idx.clamp(min=0, max=w - 1)[..., None].expand(b, k, fd))  # (B, k, 315)
            if anchor is not None:
                frames = (frames - anchor) * c.prev_memory_gain  # anchor (B, 1, 315)
            toks.append(self.mem_prev(frames) + self.mem_prev_pos)  # (B, k, D)
            valid.append(idx >= 0)
        if c.label_memory:
            if action is None:
                raise ValueError("MACVAE.decode: label_memory needs the action ids")
            toks.append(self.mem_label(action)[:, None, :])  # (B, 1, D)
            valid.append(torch.ones(b, 1, dtype=torch.bool, device=prev.device))
        return torch.cat(toks, 1), torch.cat(valid, 1)

    def prior(self, prev: Tensor, prev_len: Tensor, action: Tensor, style: Tensor) -> tuple[Tensor, Tensor]:
        """PrevNet + CurrNet: -> mu, logvar (B, K, D)."""
        s = self.prevnet_frames(prev, prev_len)
        mu_p = self.prev_mu(s) + self.transition_mu
        lv_p = self.prev_lv(s) + self.transition_lv
        mu_c, lv_c = self.curr_mu(action), self.curr_lv(action)
        if self.style_mu is not None:
            mu_c = mu_c + self.style_mu(style)
            lv_c = lv_c + self.style_lv(style)
        if self.config.shared_latent:
            return (mu_p + mu_c)[:, None], (lv_p + lv_c)[:, None]
        return torch.stack((mu_p, mu_c), 1), torch.stack((lv_p, lv_c), 1)

    def decode(self, prev: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
               z: Tensor, action: Tensor | None = None) -> Tensor:
        """z (B, K, D) -> motion (B, W, 315) in output time, zero from trans_len+curr_len on.
        action (B,) is needed with label_memory."""
        c = self.config
        b, w, fd = prev.shape
        f = L.frame_index(b, w, prev.device)  # (B, W)
        n = (trans_len + curr_len)[:, None]  # (B, 1)
        z_p, z_c = z[:, 0], z[:, -1]  # shared: the same latent for both
        memory = torch.where((f < trans_len[:, None])[..., None], z_p[:, None, :], z_c[:, None, :])  # (B, W, D)
        if c.layered_pe:
            queries = L.layered_encoding(w, trans_len, c.d_model)
        else:
            queries = L.sinusoidal(f, c.d_model)
        valid = f < n
        anchor = self.anchor_frame(prev, prev_len)[:, None, :] if c.seam_offset else None  # (B, 1, 315)
        mem_valid = valid
        extra = self.extra_memory(prev, prev_len, action, anchor)
        if extra is not None:
            memory = torch.cat((memory, extra[0]), 1)  # (B, W + M, D)
            mem_valid = torch.cat((valid, extra[1]), 1)
        self_mask = L.padding_mask(valid, w) + L.causal_mask(f)
        h = self.decoder(queries, memory, self_mask, L.padding_mask(mem_valid, w))
        out = self.dec_out(h)  # (B, W, 315) output time
        if c.seam_offset and not c.post_residual:
            out = out + anchor  # broadcast over W
        # postprocessor over [S_p, T~, S_c~, last generated frame repeated] in window time
        t = f
        src = (t - prev_len[:, None]).clamp(min=0)
        src = torch.minimum(src, (n - 1).clamp(min=0))  # (B, W)
        gen_w = torch.gather(out, 1, src[..., None].expand(b, w, fd))  # (B, W, 315)
        base = prev - anchor if c.post_residual else prev  # post_residual: S_p as residuals too
        seq = torch.where((t < prev_len[:, None])[..., None], base, gen_w)
        smooth = self.post(seq)  # (B, W, 315) window time
        if c.post_residual:
            smooth = smooth + anchor
        back = (f + prev_len[:, None]).clamp(max=w - 1)  # output f <- window t = f + l_p
        motion = torch.gather(smooth, 1, back[..., None].expand(b, w, fd))
        return motion * valid[..., None].to(motion.dtype)

    # ----- public API ---------------------------------------------------------------------------
    def forward(self, window: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
                prev_action: Tensor, action: Tensor, style: Tensor,
                eps: Tensor | None = None) -> dict[str, Tensor]:
        """Training pass (posterior sample): window (B, W, 315) canonical [S_p, T, S_c, pad].

        Returns motion (B, W, 315) in output time, post_mu/post_logvar/prior_mu/prior_logvar (B, K, D).
        """
        self._check(window, prev_len, trans_len, curr_len, action, style, prev_action=prev_action)
        b, w, _ = window.shape
        t = L.frame_index(b, w, window.device)
        prev = window * (t < prev_len[:, None])[..., None].to(window.dtype)  # only S_p reaches PrevNet/post
        post_mu, post_lv = self.posterior(window, prev_len, trans_len, curr_len, prev_action, action, style)
        prior_mu, prior_lv = self.prior(prev, prev_len, action, style)
        if eps is None:
            eps = torch.randn_like(post_mu)
        # posterior_noise < 1 (issue #15): in a trained run the latent's per-window signal (about 0.06 a
        # dimension) sat under sigma-0.16 noise; 0 removes the noise. Measured once: no gain (docs/training.md)
        z = L.reparameterize(post_mu, post_lv, eps * self.config.posterior_noise)
        motion = self.decode(prev, prev_len, trans_len, curr_len, z, action)
        return {"motion": motion, "post_mu": post_mu, "post_logvar": post_lv,
                "prior_mu": prior_mu, "prior_logvar": prior_lv}

    def sample(self, prev: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
               action: Tensor, style: Tensor, z_p: Tensor, z_c: Tensor) -> Tensor:
        """generate() without input checks (what the ONNX graph computes); prev is (B, W, 315)."""
        mu, lv = self.prior(prev, prev_len, action, style)
        eps = z_c[:, None] if self.config.shared_latent else torch.stack((z_p, z_c), 1)  # (B, K, D)
        return self.decode(prev, prev_len, trans_len, curr_len, L.reparameterize(mu, lv, eps), action)

    @torch.no_grad()
    def generate(self, prev: Tensor, prev_len: Tensor, trans_len: Tensor, curr_len: Tensor,
                 action: Tensor, style: Tensor, z_p: Tensor, z_c: Tensor) -> Tensor:
        """Prior sample. prev (B, Lp<=W, 315) canonicalized, left-aligned, frames [0, prev_len) valid;
        z_p, z_c (B, D) standard normal (z_p unused with shared_latent).
        Returns (B, W, 315): frames [0, trans_len+curr_len) are [T, S_c] in prev's canonical frame."""
        c = self.config
        if prev.dim() != 3 or prev.shape[2] != c.frame_dim or prev.shape[1] > c.window:
            raise ValueError(f"MACVAE.generate: prev must be (B, <= {c.window}, {c.frame_dim}), got {tuple(prev.shape)}")
        if prev.shape[1] < c.window:
            prev = torch.nn.functional.pad(prev, (0, 0, 0, c.window - prev.shape[1]))
        self._check(prev, prev_len, trans_len, curr_len, action, style)
        for name, zz in (("z_p", z_p), ("z_c", z_c)):
            if zz.shape != (prev.shape[0], c.latent):
                raise ValueError(f"MACVAE.generate: {name} must be ({prev.shape[0]}, {c.latent}), got {tuple(zz.shape)}")
        t = L.frame_index(prev.shape[0], c.window, prev.device)
        prev = prev * (t < prev_len[:, None])[..., None].to(prev.dtype)
        return self.sample(prev, prev_len, trans_len, curr_len, action, style, z_p, z_c)

    def _check(self, window, prev_len, trans_len, curr_len, action, style, prev_action=None) -> None:
        c = self.config
        if window.dim() != 3 or window.shape[1:] != (c.window, c.frame_dim):
            raise ValueError(f"MACVAE: window must be (B, {c.window}, {c.frame_dim}), got {tuple(window.shape)}")
        L.check_lengths("MACVAE", c.window, prev_len=prev_len, trans_len=trans_len, curr_len=curr_len)
        total = prev_len + trans_len + curr_len
        if int(total.max()) > c.window:
            raise ValueError(f"MACVAE: prev_len+trans_len+curr_len must be <= {c.window}, got {total.tolist()}")
        if int(prev_len.min()) < 1 or int((trans_len + curr_len).min()) < 1:
            raise ValueError(f"MACVAE: need prev_len >= 1 and trans_len+curr_len >= 1, got "
                             f"{prev_len.tolist()}, {(trans_len + curr_len).tolist()}")
        ids = {"action": (action, len(c.labels)), "style": (style, max(len(c.styles), 1))}
        if prev_action is not None:
            ids["prev_action"] = (prev_action, len(c.labels))
        for name, (t, n) in ids.items():
            if t.shape != prev_len.shape or t.is_floating_point():
                raise ValueError(f"MACVAE: {name} must be an integer tensor of shape {tuple(prev_len.shape)}")
            if t.numel() and (int(t.min()) < 0 or int(t.max()) >= n):
                raise ValueError(f"MACVAE: {name} ids must lie in [0, {n}), got {t.tolist()}")
