"""Can the MACVAE decoder perform each label at all? (issue #15)

    python -m export decoder-probe --ckpt runs/macvae31/ckpt.pt --recognizer runs/recognizer5/recognizer.pt \
        --out reports/issue15/decoder_probe_macvae31

For each label, up to --per-label training windows whose S_c has that label, apart for windows whose
label changes (real or synthesized) and windows that continue the same label. Each window is decoded
from its own posterior mean (eps = 0: the best case, the latent of that very motion) and the judge's
top-1 on the decoded S_c is set beside its top-1 on the real S_c of the same windows.
- real low: the judge cannot see the label (too little data to learn it); no model can score there.
- real high, decoded low: the decoder cannot reproduce the label even from its latent, so no prior or
  sampling change can help; the decoder (or its training) is the limit.
Beside the judge, the fast part of the wrists' motion (what tells a wave from a raised hand): each
wrist's position relative to the pelvis minus its HIGH_PASS-frame moving average, on the wrist that moves
more in the real S_c. "fast amplitude" is its norm decoded / real (1: as real; near 0: the oscillation is
smoothed away); "fast correlation" is the cosine between the decoded and the real fast part (1: in phase;
near 0: an oscillation of its own phase, or none; the latent does not carry the real one's phase).
Writes <out>.json and <out>.md.
"""

from __future__ import annotations

import argparse
import json
import os
from typing import Callable

import numpy as np
import torch

from ..training.examples import Data

Judge = Callable[[list[np.ndarray]], np.ndarray]  # motions (L, 315) -> logits (N, labels)
Joints = Callable[[list[np.ndarray]], list[np.ndarray]]  # motions (L, 315) -> joints (L, 22, 3), world frame

WRISTS = (20, 21)  # SMPL-H body joints: left, right wrist
PELVIS = 0
HIGH_PASS = 7      # frames of the moving average taken away (0.35 s at 20 fps: a wave's back-and-forth stays)


def fast_part(joints: np.ndarray, wrist: int) -> np.ndarray:
    """(L, J, 3) -> (L - HIGH_PASS + 1, 3): the wrist relative to the pelvis minus its centred moving
    average (only the frames where the whole average exists)."""
    w = joints[:, wrist] - joints[:, PELVIS]  # (L, 3)
    if len(w) < HIGH_PASS:
        return np.zeros((0, 3))
    kernel = np.ones(HIGH_PASS) / HIGH_PASS
    avg = np.stack([np.convolve(w[:, a], kernel, mode="valid") for a in range(3)], 1)  # (L - H + 1, 3)
    h = HIGH_PASS // 2
    return w[h:h + len(avg)] - avg


def oscillation(decoded: list[np.ndarray], real: list[np.ndarray]) -> dict:
    """Pairs of (L, J, 3) joints -> {fast_amplitude, fast_correlation}: means over the pairs whose real
    wrist moves at all (see the module docstring); NaN where none does."""
    amp, cor = [], []
    for d, r in zip(decoded, real):
        fr = {k: fast_part(r, k) for k in WRISTS}
        k = max(WRISTS, key=lambda x: float(np.linalg.norm(fr[x])))
        a, b = fast_part(d, k), fr[k]
        n = min(len(a), len(b))
        if n == 0 or np.linalg.norm(b[:n]) < 1e-6:
            continue
        a, b = a[:n], b[:n]
        amp.append(np.linalg.norm(a) / np.linalg.norm(b))
        cor.append(float((a * b).sum() / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-12)))
    return {"fast_amplitude": float(np.mean(amp)) if amp else float("nan"),
            "fast_correlation": float(np.mean(cor)) if cor else float("nan")}


@torch.no_grad()
def label_reconstruction(model, data: Data, judge: Judge, per_label: int = 16, seed: int = 0,
                         joints: Joints | None = None) -> list[dict]:
    """Rows {label, windows ("change" | "same"), n, decoded_top1, real_top1} over the labels with windows;
    with `joints`, also the oscillation figures (fast_amplitude, fast_correlation)."""
    labels = list(model.config.labels)
    g = torch.Generator().manual_seed(seed)
    rows = []
    for l, name in enumerate(labels):
        for kind in ("change", "same"):
            same = data.prev_action == l
            sel = ((data.action == l) & (~same if kind == "change" else same)).nonzero()[:, 0]
            if len(sel) == 0:
                continue
            sel = sel[torch.randperm(len(sel), generator=g)[:per_label]]
            d = data.take(sel)
            k = 1 if model.config.shared_latent else 2
            eps = torch.zeros(len(sel), k, model.config.latent)
            out = model(d.frames, d.prev_len, d.trans_len, d.curr_len, d.prev_action, d.action, d.style,
                        eps=eps)["motion"]  # (n, W, 315) output time: [T, S_c] from frame 0
            decoded, real = [], []
            for i in range(len(sel)):
                lp, lt, lc = int(d.prev_len[i]), int(d.trans_len[i]), int(d.curr_len[i])
                decoded.append(out[i, lt:lt + lc].numpy())
                real.append(d.frames[i, lp + lt:lp + lt + lc].numpy())
            row = {"label": name, "windows": kind, "n": len(sel),
                   "decoded_top1": float((judge(decoded).argmax(1) == l).mean()),
                   "real_top1": float((judge(real).argmax(1) == l).mean())}
            if joints is not None:
                row.update(oscillation(joints(decoded), joints(real)))
            rows.append(row)
    return rows


def write(rows: list[dict], out: str, command: str) -> tuple[str, str]:
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(f"{out}.json", "w") as f:
        json.dump({"command": command, "rows": rows}, f, indent=1)
    lines = ["# Decoder probe: each label decoded from its own posterior (python -m export decoder-probe)", "",
             f"    {command}", "", __doc__.split("\n\n")[2].strip(), "",
             "| label | windows | n | decoded top-1 | real top-1 | fast amplitude | fast correlation |",
             "|---|---|---|---|---|---|---|"]
    fig = lambda r, k: f"{r[k]:.2f}" if k in r else "-"
    lines += [f"| {r['label']} | {r['windows']} | {r['n']} | {r['decoded_top1']:.2f} | {r['real_top1']:.2f} | "
              f"{fig(r, 'fast_amplitude')} | {fig(r, 'fast_correlation')} |" for r in rows]
    blind = sorted({r["label"] for r in rows if r["real_top1"] < 0.5})
    lost = sorted({r["label"] for r in rows if r["real_top1"] >= 0.8 and r["decoded_top1"] < 0.5})
    lines += ["", f"Labels the judge does not see on real windows (real top-1 < 0.5 in some row): {', '.join(blind) or 'none'}.",
              f"Labels the judge sees (>= 0.8) but the decoder does not reproduce (< 0.5): {', '.join(lost) or 'none'}.", ""]
    with open(f"{out}.md", "w") as f:
        f.write("\n".join(lines))
    return f"{out}.json", f"{out}.md"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export decoder-probe", description=__doc__.split("\n")[0])
    ap.add_argument("--ckpt", required=True, help="a MACVAE checkpoint")
    ap.add_argument("--recognizer", default=None, help="default: <runs>/recognizer/recognizer.pt")
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--corpus", default="export/.cache/corpus")
    ap.add_argument("--per-label", type=int, default=16)
    ap.add_argument("--out", required=True, help="path stem: writes <out>.json and <out>.md")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    from ..data.corpus_data import load_corpus
    from ..data.extra_windows import MAX_JUNCTION_GAP_CM
    from ..models import load_checkpoint
    from ..training.examples import corpus_data
    from .eval_data import load_eval_data
    from .recognize import Recognize
    from .recognizer import load_recognizer, recognizer_path
    model, cfg = load_checkpoint(args.ckpt)
    if cfg.kind != "macvae":
        raise SystemExit(f"decoder-probe: {args.ckpt!r} holds a {cfg.kind} checkpoint, not a MACVAE")
    data = corpus_data(load_corpus(args.corpus), "macvae", "train", cfg.canon, mirrored=None,
                       extra=("continuation", "synthetic"), max_junction_gap_cm=MAX_JUNCTION_GAP_CM)
    ed = load_eval_data(args.corpus)
    rec = Recognize(load_recognizer(recognizer_path(args.recognizer, args.runs))[0], ed)
    rows = label_reconstruction(model, data, lambda m: rec(m)[0], args.per_label, joints=ed.joints_each)
    cmd = "python -m export decoder-probe " + " ".join(argv if argv is not None else __import__("sys").argv[1:])
    for path in write(rows, args.out, cmd.strip()):
        print(f"decoder-probe: wrote {path}")


if __name__ == "__main__":
    main()
