"""The small untrained models the MACVAE and ACTOR tests share."""

import torch

from export.models import build_model

D = 32  # d_model, also the latent size
STYLES = ("calm", "angry")


def tiny_model(config_cls, labels: tuple[str, ...], **kw):
    """A seeded model in eval mode: d_model D, 4 heads, one encoder and one decoder layer, FF 64, no
    dropout, two styles; kw sets the rest of the config (use_style, canon, ...)."""
    torch.manual_seed(0)
    cfg = config_cls(labels=labels, styles=STYLES, d_model=D, n_heads=4, enc_layers=1, dec_layers=1, ff=64,
                     dropout=0.0, **kw)
    return build_model(cfg).eval()
