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


@torch.no_grad()
def label_reconstruction(model, data: Data, judge: Judge, per_label: int = 16, seed: int = 0) -> list[dict]:
    """Rows {label, windows ("change" | "same"), n, decoded_top1, real_top1} over the labels with windows."""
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
            rows.append({"label": name, "windows": kind, "n": len(sel),
                         "decoded_top1": float((judge(decoded).argmax(1) == l).mean()),
                         "real_top1": float((judge(real).argmax(1) == l).mean())})
    return rows


def write(rows: list[dict], out: str, command: str) -> tuple[str, str]:
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(f"{out}.json", "w") as f:
        json.dump({"command": command, "rows": rows}, f, indent=1)
    lines = ["# Decoder probe: each label decoded from its own posterior (python -m export decoder-probe)", "",
             f"    {command}", "", __doc__.split("\n\n")[2].strip(), "",
             "| label | windows | n | decoded top-1 | real top-1 |", "|---|---|---|---|---|"]
    lines += [f"| {r['label']} | {r['windows']} | {r['n']} | {r['decoded_top1']:.2f} | {r['real_top1']:.2f} |" for r in rows]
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
    rec = Recognize(load_recognizer(recognizer_path(args.recognizer, args.runs))[0], load_eval_data(args.corpus))
    rows = label_reconstruction(model, data, lambda m: rec(m)[0], args.per_label)
    cmd = "python -m export decoder-probe " + " ".join(argv if argv is not None else __import__("sys").argv[1:])
    for path in write(rows, args.out, cmd.strip()):
        print(f"decoder-probe: wrote {path}")


if __name__ == "__main__":
    main()
