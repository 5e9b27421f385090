"""Synthetic stand-ins for the official files, for tests: a random checkpoint in the official layout
and a MultiAct_RELEASE-like folder (data/datautils/babel_label.py, recursive/stats.pkl).

The key list is written out here from the official module definitions (models/model.py,
models/modules/{priornet,transformer,postprocess}.py, torch.nn.Transformer* naming), independently
of replica.py, so a test comparing the two catches a wrong name or shape. Only what the official
config parametrises may shrink (embed_dim, nhead, layers, FF, label count); the window (120),
the 119 layered tables, 52 joints, axis-angle input and 6D output stay fixed.

Usage: python -m export official synthetic --out DIR [--small]   (writes DIR/last.pkl, DIR/release/)
"""

from __future__ import annotations

import argparse
import math
import pickle
from collections import OrderedDict
from pathlib import Path

import numpy as np
import torch

WINDOW = 120
LAYERED = 119
IN_FRAME = 159  # 52 x 3 axis-angle + 3
OUT_FRAME = 315  # 52 x 6 6D + 3
TRANSITION_ID = 4
NUM_USED = 53

SMALL = dict(embed_dim=32, nhead=2, enc_layers=1, dec_layers=2, dim_feedforward=64, num_labels=64)
OFFICIAL = dict(embed_dim=512, nhead=4, enc_layers=8, dec_layers=8, dim_feedforward=2048, num_labels=5400)


def _mha(prefix: str, d: int) -> list[tuple[str, tuple]]:
    return [(f"{prefix}.in_proj_weight", (3 * d, d)), (f"{prefix}.in_proj_bias", (3 * d,)),
            (f"{prefix}.out_proj.weight", (d, d)), (f"{prefix}.out_proj.bias", (d,))]


def _ff_norms(prefix: str, d: int, ff: int, norms: int) -> list[tuple[str, tuple]]:
    out = [(f"{prefix}.linear1.weight", (ff, d)), (f"{prefix}.linear1.bias", (ff,)),
           (f"{prefix}.linear2.weight", (d, ff)), (f"{prefix}.linear2.bias", (d,))]
    for i in range(1, norms + 1):
        out += [(f"{prefix}.norm{i}.weight", (d,)), (f"{prefix}.norm{i}.bias", (d,))]
    return out


def _bn(prefix: str, c: int) -> list[tuple[str, tuple]]:
    return [(f"{prefix}.{n}", (c,)) for n in ("weight", "bias", "running_mean", "running_var")] + \
        [(f"{prefix}.num_batches_tracked", ())]


def official_layout(embed_dim: int, enc_layers: int, dec_layers: int, dim_feedforward: int,
                    num_labels: int, s1_end_len: int = 4, **_: object) -> list[tuple[str, tuple]]:
    """(name, shape) of every tensor in DataParallel(CVAE).state_dict(), without `module.`."""
    d, ff, n, k = embed_dim, dim_feedforward, num_labels, s1_end_len
    keys = [("priornet.mean_actions.weight", (n, d)), ("priornet.logvar_actions.weight", (n, d)),
            ("priornet.pre_coder1.weight", (d, IN_FRAME * k)), ("priornet.pre_coder1.bias", (d,)),
            ("priornet.pre_coder2.weight", (d, IN_FRAME * k)), ("priornet.pre_coder2.bias", (d,))]
    keys += _bn("priornet.bn", d * k)
    keys += [("encoder.pre_coding.weight", (d, IN_FRAME + d)), ("encoder.pre_coding.bias", (d,)),
             ("encoder.action_embed.weight", (n, d))]
    for i in range(enc_layers):
        p = f"encoder.encoder.layers.{i}"
        keys += _mha(f"{p}.self_attn", d) + _ff_norms(p, d, ff, 2)
    keys += [("encoder.encoder.norm.weight", (d,)), ("encoder.encoder.norm.bias", (d,))]
    for head in ("mean", "logvar"):
        keys += [(f"encoder.{head}_conv.weight", (d, 1, 5, d)), (f"encoder.{head}_conv.bias", (d,)),
                 (f"encoder.{head}_fc.weight", (d, d)), (f"encoder.{head}_fc.bias", (d,))]
    keys += _bn("encoder.bn", d)
    for i in range(dec_layers):
        p = f"decoder.decoder.layers.{i}"
        keys += _mha(f"{p}.self_attn", d) + _mha(f"{p}.multihead_attn", d) + _ff_norms(p, d, ff, 3)
    keys += [("decoder.decoder.norm.weight", (d,)), ("decoder.decoder.norm.bias", (d,)),
             ("decoder.pos_enc.pe", (LAYERED, WINDOW, d)),
             ("decoder.post_conv.weight", (OUT_FRAME, 1, 5, d)), ("decoder.post_conv.bias", (OUT_FRAME,)),
             ("postprocessor.layer.conv1.weight", (OUT_FRAME, 1, 5, OUT_FRAME)),
             ("postprocessor.layer.conv1.bias", (OUT_FRAME,))]
    return keys


def layered_pe_numpy(frames: int, channels: int) -> np.ndarray:
    """The official decoder buffer, recomputed in numpy (float32 like the official torch code)."""
    pos = np.arange(channels, dtype=np.float32)[:, None]  # [C, 1]
    div = np.exp(np.arange(0, frames, 2, dtype=np.float32) * np.float32(-math.log(10000.0) / frames))
    arg = (pos * div.astype(np.float32)).astype(np.float32)  # [C, F/2]
    layer = np.zeros((channels, frames), np.float32)
    layer[:, 0::2], layer[:, 1::2] = np.sin(arg), np.cos(arg)
    layer = layer.T  # [F, C]: frame index = frequency axis
    pe = np.repeat(layer[None], LAYERED, axis=0)
    half = channels // 2
    for i in range(LAYERED):
        pe[i, i:, half:] = layer[: frames - i, half:]
    return pe


def _value(name: str, shape: tuple, g: torch.Generator, d: int) -> torch.Tensor:
    def uni(scale: float) -> torch.Tensor:
        return (torch.rand(shape, generator=g) * 2 - 1) * scale

    leaf = name.rsplit(".", 1)[-1]
    if name == "decoder.pos_enc.pe":
        return torch.from_numpy(layered_pe_numpy(WINDOW, d))
    if leaf == "num_batches_tracked":
        return torch.tensor(1000, dtype=torch.int64)
    if leaf == "running_var":
        return 0.5 + torch.rand(shape, generator=g)
    if leaf == "running_mean":
        return 0.1 * torch.randn(shape, generator=g)
    if name.endswith("actions.weight") or name.endswith("action_embed.weight"):
        scale = 0.3 if "logvar" in name else 0.5
        return scale * torch.randn(shape, generator=g) - (1.0 if "logvar" in name else 0.0)
    if "norm" in name or name.endswith("bn.weight") or name.endswith("bn.bias"):
        base = 1.0 if leaf == "weight" else 0.0
        return base + 0.05 * torch.randn(shape, generator=g)
    if name == "decoder.post_conv.bias":  # near-identity rotations in the official 6D layout
        bias = torch.zeros(shape)
        bias[0:312:6], bias[3:312:6] = 1.0, 1.0
        return bias + 0.05 * torch.randn(shape, generator=g)
    if name == "decoder.post_conv.weight":
        return uni(0.3 / math.sqrt(5 * d))
    if name == "postprocessor.layer.conv1.weight":  # a smoother: identity at the centre tap + noise
        w = uni(0.2 / math.sqrt(5 * OUT_FRAME))
        w[torch.arange(OUT_FRAME), 0, 2, torch.arange(OUT_FRAME)] += 1.0
        return w
    fan_in = int(np.prod(shape[1:])) if len(shape) > 1 else d
    return uni(1.0 / math.sqrt(fan_in))


def random_state_dict(seed: int = 0, prefix: str = "module.", **cfg) -> "OrderedDict[str, torch.Tensor]":
    """Random tensors with every official name and shape, keys prefixed like DataParallel's."""
    g = torch.Generator().manual_seed(seed)
    return OrderedDict((prefix + name, _value(name, shape, g, cfg["embed_dim"]))
                       for name, shape in official_layout(**cfg))


def write_release(root: Path, num_labels: int, seed: int = 0) -> dict:
    """A MultiAct_RELEASE-like folder: babel_label.py (label map + label_over_twenty) and stats.pkl.

    Labels are made-up names; ids are a random permutation of 0..num_labels-1 with 'transition' = 4.
    stats.pkl: {label_id: {"tr_len": [int, ...], "S2_len": [int, ...]}} for the 53 used labels
    (the structure main/generator.py reads). Returns {"label": ..., "used": ..., "stats": ...}."""
    if num_labels < NUM_USED + 1:
        raise ValueError(f"synthetic: need at least {NUM_USED + 1} labels, got {num_labels}")
    rng = np.random.default_rng(seed)
    ids = [i for i in rng.permutation(num_labels).tolist() if i != TRANSITION_ID]
    names = [f"synthetic action {i:04d}" for i in range(num_labels - 1)]
    label = dict(zip(names, ids))
    label["transition"] = TRANSITION_ID
    used = [names[i] for i in sorted(rng.choice(len(names), NUM_USED, replace=False).tolist())]
    rng.shuffle(used)
    stats = {label[name]: {"tr_len": rng.integers(0, 11, size=int(rng.integers(3, 9))).tolist(),
                           "S2_len": rng.integers(15, 70, size=int(rng.integers(3, 9))).tolist()}
             for name in used}
    datautils = root / "data" / "datautils"
    datautils.mkdir(parents=True, exist_ok=True)
    lines = ["label = \\", "{" + ",\n ".join(f"{k!r}: {v}" for k, v in sorted(label.items())) + "}", "",
             "label_over_twenty = [", *[f" {n!r}," for n in used], "]", ""]
    (datautils / "babel_label.py").write_text("\n".join(lines))
    (root / "recursive").mkdir(parents=True, exist_ok=True)
    with open(root / "recursive" / "stats.pkl", "wb") as f:
        pickle.dump(stats, f)
    return {"label": label, "used": used, "stats": stats}


def write_all(out: Path, small: bool = True, seed: int = 0) -> tuple[Path, Path, dict]:
    """Write out/last.pkl and out/release/; return (checkpoint path, release path, config)."""
    cfg = dict(SMALL if small else OFFICIAL)
    out.mkdir(parents=True, exist_ok=True)
    write_release(out / "release", cfg["num_labels"], seed)
    ckpt = out / "last.pkl"
    torch.save(random_state_dict(seed, **cfg), ckpt)
    return ckpt, out / "release", cfg


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export official synthetic", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--small", action="store_true", help="reduced width/depth (same key names)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    ckpt, release, cfg = write_all(args.out, args.small, args.seed)
    print(f"synthetic: wrote {ckpt} and {release} ({cfg})")
