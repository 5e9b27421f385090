"""A replica of the official MultiAct CVAE (TaeryungLee/MultiAct_RELEASE, models/), own code.

Module names and parameter shapes follow the official definitions, so the official `last.pkl`
(a state dict of DataParallel(CVAE), keys `module.<name>`) loads with strict=True (see
checkpoint.py for the prefix). The SMPL-H layer and the losses of the official CVAE own no
persistent tensors and are left out. `CVAE.generate` is the official forward in mode "gen" with the
official masks (main/generator.py builds them; masks.py here does the same), the latent noise
given as an input instead of drawn inside. Every fact used is listed in docs/official.md.

Shapes: B batch, W = 120 window frames, d embed_dim, K = S1_end_len (4), P = 159 (52x3 axis-angle
+ 3 translation) per input frame, Q = 315 (52x6 6D + 3) per output frame.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn

from export.official import posenc, rotation

NUM_JOINTS = 52
IN_FRAME = NUM_JOINTS * 3 + 3  # 159: axis-angle (input_rotation_format "axis") + translation
OUT_FRAME = NUM_JOINTS * 6 + 3  # 315: 6D (output_rotation_format "6dim") + translation
CONV_TIME = 5  # every official temporal convolution has kernel 5 frames


@dataclass(frozen=True)
class OfficialConfig:
    """The parts of main/config.py that shape the network (defaults = the official release)."""

    num_labels: int  # len(babel_label.label): rows of every action embedding
    embed_dim: int = 512
    nhead: int = 4
    enc_layers: int = 8
    dec_layers: int = 8
    dim_feedforward: int = 2048
    dropout: float = 0.1
    activation: str = "gelu"
    s1_end_len: int = 4
    max_input_len: int = 120
    transition_id: int = 4  # main/generator.py: labels = [prev_label, 4, label]

    def to_dict(self) -> dict:
        return asdict(self)


class PriorNet(nn.Module):
    """PrevNet + CurrNet (models/modules/priornet.py). `bn` exists in the official model, unused."""

    def __init__(self, cfg: OfficialConfig):
        super().__init__()
        d, k = cfg.embed_dim, cfg.s1_end_len
        self.embed_dim, self.s1_end_len = d, k
        self.mean_actions = nn.Embedding(cfg.num_labels, d)
        self.logvar_actions = nn.Embedding(cfg.num_labels, d)
        self.pre_coder1 = nn.Linear(IN_FRAME * k, d)
        self.pre_coder2 = nn.Linear(IN_FRAME * k, d)
        self.relu = nn.ReLU(inplace=True)
        self.bn = nn.BatchNorm1d(d * k)

    def forward(self, s1_end: torch.Tensor, labels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """s1_end [B, K, 159], labels [B, 2] (transition id, action id) -> mu, logvar [B, 2, d]."""
        flat = s1_end.reshape(-1, IN_FRAME * self.s1_end_len)  # [B, K*159]
        pre_mu = self.pre_coder1(flat).unsqueeze(1)  # [B, 1, d]
        pre_logvar = self.pre_coder2(flat).unsqueeze(1)
        mu_tr = self.mean_actions(labels[:, :1]) + pre_mu  # [B, 1, d]
        logvar_tr = self.logvar_actions(labels[:, :1]) + pre_logvar
        mu_c = self.mean_actions(labels[:, 1:])  # [B, 1, d]
        logvar_c = self.logvar_actions(labels[:, 1:])
        return torch.cat((mu_tr, mu_c), dim=1), torch.cat((logvar_tr, logvar_c), dim=1)


def replicate_time(x: torch.Tensor, before: int, after: int) -> torch.Tensor:
    """Pad x [B, T, C] along T by repeating its first/last frame (F.pad mode="replicate")."""
    parts = [x[:, :1].expand(-1, before, -1)] if before else []
    parts.append(x)
    if after:
        parts.append(x[:, -1:].expand(-1, after, -1))
    return torch.cat(parts, dim=1)


def time_conv(conv: nn.Conv2d, x: torch.Tensor) -> torch.Tensor:
    """Official Conv2d(1, C_out, (5, C_in)) over time: x [B, T+4, C_in] -> [B, T, C_out]."""
    return conv(x.unsqueeze(1)).squeeze(3).transpose(1, 2)


class Encoder(nn.Module):
    """CVAETransformerEncoder (training-time posterior); kept for the state dict and completeness."""

    def __init__(self, cfg: OfficialConfig):
        super().__init__()
        d = cfg.embed_dim
        self.pre_coding = nn.Linear(IN_FRAME + d, d)
        self.action_embed = nn.Embedding(cfg.num_labels, d)
        layer = nn.TransformerEncoderLayer(
            d_model=d, nhead=cfg.nhead, dim_feedforward=cfg.dim_feedforward,
            dropout=cfg.dropout, activation=cfg.activation,
        )
        self.encoder = nn.TransformerEncoder(layer, cfg.enc_layers, nn.LayerNorm(d), enable_nested_tensor=False)
        self.mean_conv = nn.Conv2d(1, d, (CONV_TIME, d), stride=1)
        self.mean_fc = nn.Linear(d, d)
        self.logvar_conv = nn.Conv2d(1, d, (CONV_TIME, d), stride=1)
        self.logvar_fc = nn.Linear(d, d)
        self.bn = nn.BatchNorm2d(d)
        self.relu = nn.ReLU(inplace=True)

    def _head(self, conv: nn.Conv2d, fc: nn.Linear, padded: torch.Tensor) -> torch.Tensor:
        h = conv(padded.unsqueeze(1))  # [B, d, W, 1]
        h = self.relu(self.bn(h)).transpose(1, 3).squeeze(1)  # [B, W, d]
        return fc(h)

    def forward(self, encoder_input, label_mask, valid_mask, subaction_mean_mask):
        """encoder_input [B, W, 159], label_mask [B, W] ids, valid_mask [B, W],
        subaction_mean_mask [B, W, S] (per-sub-action averaging weights) -> mean, logvar [B, S-1, d]."""
        x = self.pre_coding(torch.cat((encoder_input, self.action_embed(label_mask)), dim=2))  # [B, W, d]
        x = x + posenc.sinusoid_table(x.shape[1], x.shape[2]).to(x)  # PositionalEncoding(W) quirk
        encoded = self.encoder(x.transpose(0, 1), src_key_padding_mask=valid_mask == 0).transpose(0, 1)
        padded = replicate_time(encoded, 2, 2)  # [B, W+4, d]
        mean = self._head(self.mean_conv, self.mean_fc, padded)
        logvar = self._head(self.logvar_conv, self.logvar_fc, padded)
        mean = torch.matmul(mean.transpose(1, 2), subaction_mean_mask).transpose(1, 2)  # [B, S, d]
        logvar = torch.matmul(logvar.transpose(1, 2), subaction_mean_mask).transpose(1, 2)
        return mean[:, 1:], logvar[:, 1:]


class LayeredPositionalEncoding(nn.Module):
    """Holds the official persistent buffer `pe` [119, W, d]; forward adds pe[transition_len]."""

    def __init__(self, frames: int, channels: int):
        super().__init__()
        self.register_buffer("pe", posenc.layered_table(frames, channels))

    def forward(self, x: torch.Tensor, transition_len: torch.Tensor) -> torch.Tensor:
        return x + self.pe[transition_len]


class Decoder(nn.Module):
    """CVAETransformerDecoder: queries = layered encodings, memory = z per frame, causal conv out."""

    def __init__(self, cfg: OfficialConfig):
        super().__init__()
        d = cfg.embed_dim
        self.embed_dim = d
        layer = nn.TransformerDecoderLayer(
            d_model=d, nhead=cfg.nhead, dim_feedforward=cfg.dim_feedforward,
            dropout=cfg.dropout, activation=cfg.activation,
        )
        self.decoder = nn.TransformerDecoder(layer, cfg.dec_layers, nn.LayerNorm(d))
        self.pos_enc = LayeredPositionalEncoding(cfg.max_input_len, d)
        self.post_conv = nn.Conv2d(1, OUT_FRAME, (CONV_TIME, d), stride=1)

    def run(self, target: torch.Tensor, memory: torch.Tensor, pad: torch.Tensor) -> torch.Tensor:
        """target, memory [B, W, d]; pad [B, W] bool (True = padded) -> 6D+trans [B, W, 315].

        One mask serves as tgt and memory key padding (official); tgt_mask is causal."""
        w = target.shape[1]
        causal = torch.triu(torch.ones(w, w, dtype=torch.bool), diagonal=1)
        decoded = self.decoder(
            tgt=target.transpose(0, 1), memory=memory.transpose(0, 1), tgt_mask=causal,
            tgt_key_padding_mask=pad, memory_key_padding_mask=pad, tgt_is_causal=True,
        ).transpose(0, 1)  # [B, W, d]
        return time_conv(self.post_conv, replicate_time(decoded, 4, 0))  # causal: 4 frames before

    def forward(self, z: torch.Tensor, output_mask: torch.Tensor, transition_len: torch.Tensor) -> torch.Tensor:
        """z [B, 2, d] (z_p, z_c), output_mask [B, W] in {0,1,2}, transition_len [B] -> [B, W, 315]."""
        b, w = output_mask.shape
        z_zeroadd = torch.cat((torch.zeros(b, 1, self.embed_dim, dtype=z.dtype), z), dim=1)  # [B, 3, d]
        memory = z_zeroadd[torch.arange(b).unsqueeze(1), output_mask]  # [B, W, d]
        target = self.pos_enc(torch.zeros(b, w, self.embed_dim), transition_len)
        return self.run(target, memory, output_mask == 0)


class ConvolutionPostprocessor(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv1 = nn.Conv2d(1, OUT_FRAME, (CONV_TIME, OUT_FRAME), stride=1)

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        """pose [B, W, 315] -> [B, W, 315]: 5-frame conv, replicate-padded 2 frames each side."""
        return time_conv(self.conv1, replicate_time(pose, 2, 2))


class Postprocess(nn.Module):
    """models/modules/postprocess.py with postprocessor "convolution", post_inner_dim "6dim"."""

    def __init__(self):
        super().__init__()
        self.layer = ConvolutionPostprocessor()

    def forward(self, pose: torch.Tensor) -> torch.Tensor:
        return self.layer(pose)


class CVAE(nn.Module):
    """The official CVAE's learned parts; names match last.pkl (without `module.`)."""

    def __init__(self, cfg: OfficialConfig):
        super().__init__()
        self.cfg = cfg
        self.priornet = PriorNet(cfg)
        self.encoder = Encoder(cfg)
        self.decoder = Decoder(cfg)
        self.postprocessor = Postprocess()

    @torch.no_grad()
    def generate(self, inputs: dict, eps: torch.Tensor) -> dict:
        """Official CVAE.forward(inputs, "gen") up to the 6D output, with the noise given.

        inputs: the official batch (masks.py): smpl_param [B, W, 156] axis-angle, smpl_trans
        [B, W, 3], labels [B, 3], frame_length [B, 3], S1_end_mask, subaction_mask, output_mask
        [B, W]. eps [B, 2, d] standard normal. Returns window [B, W, 315] (the postprocessed
        6D+trans window in the official 6D convention, S_p frames included), mu, logvar [B, 2, d].
        """
        smpl_param, smpl_trans = inputs["smpl_param"].float(), inputs["smpl_trans"].float()
        b, w = smpl_param.shape[:2]
        encoder_input = torch.cat((smpl_param, smpl_trans), dim=2)  # [B, W, 159]
        s1_end = encoder_input[inputs["S1_end_mask"] == 1].reshape(b, self.cfg.s1_end_len, -1)
        mu, logvar = self.priornet(s1_end, inputs["labels"][:, 1:])
        z = eps * torch.exp(0.5 * logvar) + mu  # reparameterize: eps * sigma + mu
        dec = self.decoder(z, inputs["output_mask"], inputs["frame_length"][:, 1])  # [B, W, 315]
        # model_fill_last_frame: start from the decoder frame at sum(frame_length) - 1 everywhere ...
        last = dec[torch.arange(b), inputs["frame_length"].sum(dim=1) - 1]  # [B, 315]
        window = last.unsqueeze(1).expand(b, w, OUT_FRAME).clone()
        # ... S_p (subaction 0, which in generation also covers the tail) gets 6D of the input ...
        s1 = inputs["subaction_mask"] == 0
        s1_6d = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(smpl_param[s1].reshape(-1, NUM_JOINTS, 3)))
        window[s1] = torch.cat((s1_6d.reshape(-1, NUM_JOINTS * 6), smpl_trans[s1]), dim=1)
        # ... and [T, S_c] (subaction > 0) the decoder frames where output_mask > 0, in order.
        window[inputs["subaction_mask"] > 0] = dec[inputs["output_mask"] > 0]
        return {"window": self.postprocessor(window), "mu": mu, "logvar": logvar}
