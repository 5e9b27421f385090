"""ACTOR-style action-conditioned Transformer VAE (Petrovich et al. 2021): the first MultiAct step.

Motion: W frames of 315, frames [0, length) valid, canonical start (first frame face-front
canonicalized about itself: horizontally at the origin, facing fixed; its height is kept).
- Encoder (training only): tokens [mu_query[a] (+ style), sigma_query[a] (+ style), linear(x_1..x_L)]
  + sinusoid -> Transformer encoder (padding masked) -> tokens 0, 1 = posterior mu, logvar.
- Prior: label-conditioned N(prior_mu[a] (+ style), exp(prior_logvar[a] (+ style))).
- Decoder: memory = one token z + action_bias[a] (+ style_bias[s]); queries = sinusoid of the frame
  index; Transformer decoder (padding masked, not causal); linear to 315; zero from `length` on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn as nn

from . import layers as L
from .config import ModelConfig

Tensor = torch.Tensor


@dataclass
class ActorConfig(ModelConfig):
    """Everything that rebuilds an ACTOR model; saved inside every checkpoint."""
    kind: str = field(default="actor", init=False)


class Actor(nn.Module):
    def __init__(self, config: ActorConfig):
        super().__init__()
        c = self.config = config
        d, nl, ns = c.d_model, len(c.labels), len(c.styles)
        self.mu_query = nn.Embedding(nl, d)
        self.sigma_query = nn.Embedding(nl, d)
        self.style_mu_query = nn.Embedding(ns, d) if c.use_style else None
        self.style_sigma_query = nn.Embedding(ns, d) if c.use_style else None
        self.frame_in = nn.Linear(c.frame_dim, d)
        self.encoder = L.Encoder(c.enc_layers, d, c.n_heads, c.ff, c.dropout, c.activation)
        self.prior_mu = nn.Embedding(nl, d)
        self.prior_lv = nn.Embedding(nl, d)
        self.style_prior_mu = nn.Embedding(ns, d) if c.use_style else None
        self.style_prior_lv = nn.Embedding(ns, d) if c.use_style else None
        for emb in (self.prior_lv, self.style_prior_lv):
            if emb is not None:
                nn.init.zeros_(emb.weight)
        self.action_bias = nn.Embedding(nl, d)
        self.style_bias = nn.Embedding(ns, d) if c.use_style else None
        self.decoder = L.Decoder(c.dec_layers, d, c.n_heads, c.ff, c.dropout, c.activation)
        self.out = nn.Linear(d, c.frame_dim)

    def _with_style(self, base: Tensor, emb: nn.Module | None, style: Tensor) -> Tensor:
        return base if emb is None else base + emb(style)

    def posterior(self, motion: Tensor, length: Tensor, action: Tensor, style: Tensor) -> tuple[Tensor, Tensor]:
        """motion (B, W, 315) -> mu, logvar (B, D)."""
        c = self.config
        b, w, _ = motion.shape
        mu_tok = self._with_style(self.mu_query(action), self.style_mu_query, style)  # (B, D)
        sg_tok = self._with_style(self.sigma_query(action), self.style_sigma_query, style)
        tokens = torch.cat((mu_tok[:, None], sg_tok[:, None], self.frame_in(motion)), 1)  # (B, W+2, D)
        pos = L.frame_index(b, w + 2, motion.device)
        tokens = tokens + L.sinusoidal(pos, c.d_model)
        valid = (pos < 2) | (pos - 2 < length[:, None])  # (B, W+2)
        h = self.encoder(tokens, L.padding_mask(valid, w + 2))
        return h[:, 0], h[:, 1]

    def prior(self, action: Tensor, style: Tensor) -> tuple[Tensor, Tensor]:
        mu = self._with_style(self.prior_mu(action), self.style_prior_mu, style)
        lv = self._with_style(self.prior_lv(action), self.style_prior_lv, style)
        return mu, lv

    def decode(self, z: Tensor, action: Tensor, style: Tensor, length: Tensor) -> Tensor:
        """z (B, D) -> motion (B, W, 315), zero from length on."""
        c = self.config
        b = z.shape[0]
        memory = self._with_style(z + self.action_bias(action), self.style_bias, style)[:, None]  # (B, 1, D)
        f = L.frame_index(b, c.window, z.device)  # (B, W)
        valid = f < length[:, None]
        h = self.decoder(L.sinusoidal(f, c.d_model), memory, L.padding_mask(valid, c.window), None)
        return self.out(h) * valid[..., None].to(h.dtype)

    def forward(self, motion: Tensor, length: Tensor, action: Tensor, style: Tensor,
                eps: Tensor | None = None) -> dict[str, Tensor]:
        """Training pass: motion (B, W, 315) canonical-start, frames [0, length) valid."""
        self._check(length, action, style)
        c = self.config
        if motion.dim() != 3 or motion.shape[1:] != (c.window, c.frame_dim):
            raise ValueError(f"Actor: motion must be (B, {c.window}, {c.frame_dim}), got {tuple(motion.shape)}")
        post_mu, post_lv = self.posterior(motion, length, action, style)
        prior_mu, prior_lv = self.prior(action, style)
        if eps is None:
            eps = torch.randn_like(post_mu)
        out = self.decode(L.reparameterize(post_mu, post_lv, eps), action, style, length)
        return {"motion": out, "post_mu": post_mu[:, None], "post_logvar": post_lv[:, None],
                "prior_mu": prior_mu[:, None], "prior_logvar": prior_lv[:, None]}

    def sample(self, action: Tensor, style: Tensor, length: Tensor, z: Tensor) -> Tensor:
        """generate() without input checks (what the ONNX graph computes)."""
        mu, lv = self.prior(action, style)
        return self.decode(L.reparameterize(mu, lv, z), action, style, length)

    @torch.no_grad()
    def generate(self, action: Tensor, style: Tensor, length: Tensor, z: Tensor) -> Tensor:
        """Prior sample: action, style, length (B,) int64, z (B, D) standard normal -> (B, W, 315)."""
        self._check(length, action, style)
        if z.shape != (length.shape[0], self.config.latent):
            raise ValueError(f"Actor.generate: z must be ({length.shape[0]}, {self.config.latent}), got {tuple(z.shape)}")
        return self.sample(action, style, length, z)

    def _check(self, length: Tensor, action: Tensor, style: Tensor) -> None:
        c = self.config
        L.check_lengths("Actor", c.window, length=length)
        if int(length.min()) < 1:
            raise ValueError(f"Actor: length must be >= 1, got {length.tolist()}")
        for name, t, n in (("action", action, len(c.labels)), ("style", style, max(len(c.styles), 1))):
            if t.shape != length.shape or t.is_floating_point():
                raise ValueError(f"Actor: {name} must be an integer tensor of shape {tuple(length.shape)}")
            if t.numel() and (int(t.min()) < 0 or int(t.max()) >= n):
                raise ValueError(f"Actor: {name} ids must lie in [0, {n}), got {t.tolist()}")
