"""The finished seam against the continuous-seam rule (finishing's SEAM_CONTINUOUS_RATIO).

    python -m export seam-sweep --bundle public/models [--bundle B2 ...] [--name N1 --name N2 ...]
        [--ratios 1.2 1.0 0.8 0.5 0]
        [--out reports/issue15/seam_sweep]

For every bundle: one crop per distinct test boundary (test split by take, seed 0), MACVAE and ACTOR +
interpolation generated once from the real S_p (seed 0), then finished (all stages, the page's default)
with each ratio; the seam figures of export/evaluation/seams.py (jump, fastest joint, velocity mismatch,
speed after) and the share of seams the rule left alone. `real` is the real continuation of the same S_p.
One sample set, no repetitions: the evaluation's `+finish` rows give the intervals of the ratio shipped.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

KEYS = ("jump_cm", "jump_max_cm", "velocity_mismatch", "speed_after")


def _table(data, triples) -> dict[str, float]:
    from . import seams
    full = [np.concatenate(x) for x in triples]
    j, ln = data.joints(full)  # (B, T, 52, 3), lengths
    tb = seams.seam_table([j[i, :ln[i]] for i in range(len(full))], [len(p) for p, _, _ in triples], 20.0)
    return {k: float(np.mean(tb[k])) for k in KEYS}


def sweep(data, bundle: str, ratios: list[float], log=print, name: str | None = None) -> list[dict]:
    from ..finishing import finish_body, finish_motion
    from ..body.asset import load_body
    from ..paths import BODY
    from .methods import Generators, generate
    from .variants import OnnxModel, bundle_models

    bundle_path, bundle = bundle, name or bundle
    models = {k: OnnxModel(p, c, 1) for k, (p, c) in bundle_models(bundle_path).items()}
    w = data.windows["test"]
    idx = w.one_per_boundary(np.random.default_rng(0))
    triples = [(w.part(i, "prev"), w.part(i, "trans"), w.part(i, "curr")) for i in idx]
    gens = Generators(models, np.asarray(data.rest_joints), list(data.parents), {})
    _, sole_y = finish_body(load_body(BODY))  # the soles of the page's body; joints as the evaluation's (methods.py)
    rest = np.asarray(data.rest_joints)
    rows = [{"bundle": bundle, "method": "real", "ratio": None, "left_alone": None, **_table(data, triples)}]
    for method in ("macvae", "actor_interp"):
        out = generate(method, gens, [t[0] for t in triples], w.action[idx], w.trans_len[idx], w.curr_len[idx],
                       w.style[idx], torch.Generator().manual_seed(0))
        rows.append({"bundle": bundle, "method": method, "ratio": None, "left_alone": None, **_table(data, out)})
        for ratio in ratios:
            done, alone = [], 0
            for p, t, c in out:
                frames = np.concatenate([p, t, c]).astype(np.float32)  # (Tp + Tt + Tc, 315)
                f, rep = finish_motion(frames, rest, sole_y, [(0, 0), (len(p), len(t))], continuous_ratio=ratio)
                alone += rep[1]["seam_cm"] == 0.0
                done.append((f[:len(p)], f[len(p):len(p) + len(t)], f[len(p) + len(t):]))
            row = {"bundle": bundle, "method": f"{method}+finish", "ratio": ratio, "left_alone": alone / len(out),
                   **_table(data, done)}
            log(f"seam-sweep: {bundle} {row['method']} ratio {ratio}: jump {row['jump_cm']:.3f} cm, "
                f"left alone {row['left_alone']:.2f}")
            rows.append(row)
    return rows


def markdown(rows: list[dict], n: int, cmd: str) -> str:
    out = ["# Finished seam vs the continuous-seam rule (python -m export seam-sweep)", "", f"    {cmd}", "",
           f"One crop per distinct test boundary ({n}, test split by take), one sample each (seed 0); finishing with "
           "all stages. ratio: SEAM_CONTINUOUS_RATIO (a seam whose raw frames s..s+3 each move at most ratio x the "
           "step before is left alone); left_alone: the share of seams it left alone. Figures as in "
           "export/evaluation/seams.py (cm, m/s).", "",
           "| bundle | method | ratio | left_alone | jump_cm | jump_max_cm | velocity_mismatch | speed_after |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = "" if r["ratio"] is None else f"{r['ratio']:g}"
        alone = "" if r["left_alone"] is None else f"{r['left_alone']:.2f}"
        out.append(f"| {r['bundle']} | {r['method']} | {ratio} | {alone} | " + " | ".join(f"{r[k]:.3f}" for k in KEYS) + " |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> None:
    from .eval_data import load_eval_data
    ap = argparse.ArgumentParser(prog="python -m export seam-sweep", description=__doc__.split("\n")[0])
    ap.add_argument("--bundle", action="append", required=True, help="a model folder (repeat for several)")
    ap.add_argument("--name", action="append", default=[], help="a name for each --bundle in the report (default: its path)")
    ap.add_argument("--ratios", type=float, nargs="+", default=[1.2, 1.0, 0.8, 0.5, 0.0])
    ap.add_argument("--corpus", default=None)
    ap.add_argument("--out", default="reports/issue15/seam_sweep", help="writes <out>.json and <out>.md")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    data = load_eval_data(args.corpus)
    names = args.name + args.bundle[len(args.name):]
    rows = [r for b, nm in zip(args.bundle, names) for r in sweep(data, b, args.ratios, name=nm)]
    n = len(data.windows["test"].one_per_boundary(np.random.default_rng(0)))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cmd = "python -m export seam-sweep " + " ".join(f"--bundle {b}" for b in args.bundle) + \
        "".join(f" --name {x}" for x in args.name) + \
        " --ratios " + " ".join(f"{r:g}" for r in args.ratios) + f" --out {args.out}"
    out.with_suffix(".json").write_text(json.dumps({"boundaries": n, "rows": rows}, indent=1))
    out.with_suffix(".md").write_text(markdown(rows, n, cmd))
    print(markdown(rows, n, cmd))
