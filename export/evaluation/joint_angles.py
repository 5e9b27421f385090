"""Per-joint local rotation angles (deg) of real windows, MACVAE reconstructions and rollouts.

    python -m export joint-angles --macvae runs/macvae/ckpt.pt --actor runs/actor/ckpt.pt

A diagnostic, not a metric: the recognizer and the FIDs see joint positions only, and a pair of
opposite twists about a bone's own axis on two chained joints (e.g. spine1 and spine2 each turned
~180 deg) leaves every joint position unchanged while the skin pinches at the waist.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from ..data.corpus_data import load_corpus
from ..geometry import frame as frame_mod
from ..models import load_checkpoint
from ..training.examples import corpus_data
from . import rollout

JOINTS = {3: "spine1", 6: "spine2", 9: "spine3", 12: "neck", 16: "l_shoulder", 17: "r_shoulder"}


def angles(frames: np.ndarray) -> np.ndarray:
    """frames (N, 315) -> (N, 52) angle of each joint's local rotation (deg)."""
    rots, _ = frame_mod.unpack(torch.as_tensor(frames, dtype=torch.float64))  # (N, 52, 3, 3)
    cos = ((rots.diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2).clamp(-1, 1)  # trace -> cos(angle)
    return np.degrees(torch.arccos(cos).numpy())


def _row(name: str, a: np.ndarray) -> str:
    cells = [f"{np.median(a[:, j]):.1f} ({100 * (a[:, j] > 90).mean():.0f}%)" for j in JOINTS]
    return f"| {name} | {len(a)} | " + " | ".join(cells) + " |"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export joint-angles", description=__doc__.split("\n")[0])
    ap.add_argument("--macvae", required=True)
    ap.add_argument("--actor", required=True)
    ap.add_argument("--windows", type=int, default=64, help="val windows to reconstruct")
    args = ap.parse_args(argv)
    torch.manual_seed(0)
    macvae, cfg = load_checkpoint(args.macvae)
    actor, _ = load_checkpoint(args.actor)
    macvae.eval(), actor.eval()
    val = corpus_data(load_corpus(), "macvae", "val", canon=cfg.canon)
    b = val.take(torch.arange(0, len(val), max(1, len(val) // args.windows))[:args.windows])
    n = (b.trans_len + b.curr_len).tolist()
    real = np.concatenate([b.frames[i, b.prev_len[i]:b.prev_len[i] + n[i]].numpy() for i in range(len(b))])
    with torch.no_grad():
        k = 1 if cfg.shared_latent else 2
        out = macvae(b.frames, b.prev_len, b.trans_len, b.curr_len, b.prev_action, b.action, b.style,
                     eps=torch.zeros(len(b), k, cfg.latent))["motion"].numpy()  # (B, W, 315) output time
        recon = np.concatenate([out[i, :n[i]] for i in range(len(b))])
        labels = list(cfg.labels)
        seq = [labels.index(x) if x in labels else 0 for x in ("walk", "wave-right-hand", "bow", "raise-up-both-hands", "walk")]
        long = rollout.multiact(actor, macvae, np.array([seq] * 8), np.full(len(labels), 10), np.full(len(labels), 60),
                                torch.Generator().manual_seed(0))
    first = np.concatenate([m.frames[:m.steps[0].end] for m in long])
    later = np.concatenate([m.frames[m.steps[0].end:] for m in long])
    print("median local rotation angle (deg), and the share of frames above 90 deg:\n")
    print("| frames | n | " + " | ".join(JOINTS.values()) + " |")
    print("|---|---|" + "---|" * len(JOINTS))
    for name, f in (("real val windows [T, S_c]", real), ("MACVAE reconstruction (posterior mean)", recon),
                    ("rollout step 1 (ACTOR)", first), ("rollout steps 2-5 (MACVAE)", later)):
        print(_row(name, angles(f)))
