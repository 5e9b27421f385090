"""Our macvae ONNX contract (docs/contracts.md) around the official CVAE's generation path.

One recurrent step, all in the graph, no data-dependent shapes (window W = 120 fixed, batch B free):
1. prev (our 6D rows) -> matrices -> axis-angle [B, W, 156] for the official input; frames at and
   after prev_len are zeroed, as main/generator.py does.
2. PrevNet on the last 4 frames of S_p (gathered at prev_len - 4 .. prev_len - 1), CurrNet rows of
   the chosen label; z = eps * exp(logvar / 2) + mu (the official reparameterisation, eps = z_p, z_c).
3. Decoder: memory z_p on [0, l_t), z_c on [l_t, l_t + l_c), padding after; queries = the layered
   positional encoding computed from trans_len; causal 5-frame conv to 315.
4. The official postprocessor window [S_p 6D from the axis-angle, decoder frames shifted to start at
   prev_len, identity/zero tail] -> 5-frame conv.
5. Output frames [prev_len, prev_len + l_t + l_c) moved to [0, l_t + l_c), converted from the
   official 6D convention (columns) to ours (rows); the rest zero.
Valid inputs: 4 <= prev_len, 0 <= trans_len < 119, 1 <= curr_len, prev_len + trans_len + curr_len
<= 120 (indices are clamped so other values stay finite, but the result is then meaningless).
"""

from __future__ import annotations

import torch
from torch import nn

from export.official import posenc, rotation
from export.official.replica import CVAE, NUM_JOINTS, OUT_FRAME, replicate_time, time_conv

INPUT_NAMES = ["prev", "prev_len", "trans_len", "curr_len", "action", "style", "z_p", "z_c"]
OUTPUT_NAMES = ["motion"]


def gather_frames(x: torch.Tensor, index: torch.Tensor) -> torch.Tensor:
    """x [B, T, C], index [B, K] int64 (clamped to [0, T-1]) -> x[b, index[b, k]] [B, K, C]."""
    index = torch.clamp(index, 0, x.shape[1] - 1)
    return torch.gather(x, 1, index.unsqueeze(-1).expand(-1, -1, x.shape[2]))


class MacvaeWrapper(nn.Module):
    """forward(prev, prev_len, trans_len, curr_len, action, style, z_p, z_c) -> motion [B, W, 315].

    action indexes `label_ids` (official BABEL ids of the manifest's labels, in manifest order);
    the CurrNet/PrevNet embedding rows of those ids (and of the transition id) are copied in.
    """

    def __init__(self, cvae: CVAE, label_ids: list[int]):
        super().__init__()
        cfg = cvae.cfg
        self.window, self.d, self.k = cfg.max_input_len, cfg.embed_dim, cfg.s1_end_len
        rows = torch.tensor(list(label_ids) + [cfg.transition_id], dtype=torch.int64)
        if int(rows.max()) >= cfg.num_labels or int(rows.min()) < 0:
            raise ValueError(f"wrapper: label ids {list(label_ids)} exceed the {cfg.num_labels} embedding rows")
        prior = cvae.priornet
        self.register_buffer("mean_rows", prior.mean_actions.weight.detach()[rows].clone())  # [L+1, d]
        self.register_buffer("logvar_rows", prior.logvar_actions.weight.detach()[rows].clone())
        self.num_labels = len(label_ids)
        self.pre_coder1, self.pre_coder2 = prior.pre_coder1, prior.pre_coder2
        self.decoder = cvae.decoder.decoder
        self.post_conv = cvae.decoder.post_conv
        self.post = cvae.postprocessor.layer.conv1
        self.run_decoder = cvae.decoder.run

    def forward(self, prev, prev_len, trans_len, curr_len, action, style, z_p, z_c):
        b, w = prev.shape[0], self.window
        t = torch.arange(w, dtype=torch.int64).unsqueeze(0)  # [1, W]
        in_prev = (t < prev_len.unsqueeze(1)).unsqueeze(-1)  # [B, W, 1]
        # 1. official input: axis-angle + translation, zero outside S_p
        mats = rotation.rot6d_rows_to_matrix(prev[..., : NUM_JOINTS * 6].reshape(b, w, NUM_JOINTS, 6))
        aa = rotation.matrix_to_axis_angle(mats).reshape(b, w, NUM_JOINTS * 3)  # [B, W, 156]
        param = torch.where(in_prev, aa, torch.zeros_like(aa))
        trans = torch.where(in_prev, prev[..., NUM_JOINTS * 6:], torch.zeros_like(prev[..., :3]))
        # 2. PrevNet / CurrNet and the reparameterisation
        s1_index = prev_len.unsqueeze(1) - self.k + torch.arange(self.k).unsqueeze(0)  # [B, K]
        s1_end = gather_frames(torch.cat((param, trans), dim=2), s1_index).reshape(b, -1)  # [B, K*159]
        tr_row = torch.full_like(action, self.num_labels)
        mu_p = self.mean_rows[tr_row] + self.pre_coder1(s1_end)  # [B, d]
        logvar_p = self.logvar_rows[tr_row] + self.pre_coder2(s1_end)
        mu_c, logvar_c = self.mean_rows[action], self.logvar_rows[action]
        zp = z_p * torch.exp(0.5 * logvar_p) + mu_p  # [B, d]
        zc = z_c * torch.exp(0.5 * logvar_c) + mu_c
        # 3. decoder (decoder time starts at the transition)
        in_tr = (t < trans_len.unsqueeze(1)).unsqueeze(-1)  # [B, W, 1]
        gen_len = trans_len + curr_len  # [B]
        in_gen = t < gen_len.unsqueeze(1)  # [B, W]
        memory = torch.where(in_tr, zp.unsqueeze(1), zc.unsqueeze(1)) * in_gen.unsqueeze(-1).to(zp.dtype)
        target = posenc.layered_encoding(trans_len, w, self.d)  # [B, W, d]
        dec = self.run_decoder(target, memory, ~in_gen)  # [B, W, 315]
        # 4. postprocessor window: S_p and the tail from the input, [T, S_c] from the decoder
        s1_6d = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(param.reshape(b, w, NUM_JOINTS, 3)))
        from_input = torch.cat((s1_6d.reshape(b, w, NUM_JOINTS * 6), trans), dim=2)  # [B, W, 315]
        shifted = gather_frames(dec, t - prev_len.unsqueeze(1))  # dec[t - prev_len]
        rel = t - prev_len.unsqueeze(1)
        in_new = ((rel >= 0) & (rel < gen_len.unsqueeze(1))).unsqueeze(-1)  # [B, W, 1]
        window = time_conv(self.post, replicate_time(torch.where(in_new, shifted, from_input), 2, 2))
        # 5. [T, S_c] to the front, official 6D (columns) -> ours (rows)
        out = gather_frames(window, t + prev_len.unsqueeze(1))  # [B, W, 315]
        rot = rotation.official_rot6d_to_matrix(out[..., : NUM_JOINTS * 6].reshape(b, w, NUM_JOINTS, 6))
        motion = torch.cat((rotation.matrix_to_rot6d_rows(rot).reshape(b, w, NUM_JOINTS * 6), out[..., -3:]), dim=2)
        motion = motion * in_gen.unsqueeze(-1).to(motion.dtype)
        return motion + 0.0 * style.to(motion.dtype).view(-1, 1, 1)  # style: accepted, ignored


def example_inputs(batch: int, window: int, latent: int) -> tuple[torch.Tensor, ...]:
    """Well-formed inputs for tracing/export: identity prev of 10 frames, l_t 5, l_c 30."""
    prev = torch.zeros(batch, window, OUT_FRAME)
    prev[..., 0: NUM_JOINTS * 6: 6] = 1.0  # R00 of every joint
    prev[..., 4: NUM_JOINTS * 6: 6] = 1.0  # R11
    full = lambda v: torch.full((batch,), v, dtype=torch.int64)  # noqa: E731
    return (prev, full(10), full(5), full(30), full(0), full(0),
            torch.zeros(batch, latent), torch.zeros(batch, latent))
