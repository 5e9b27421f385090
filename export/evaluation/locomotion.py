"""Does locomotion step and travel? (issue #15) The three figures the main harness does not give:

    python -m export locomotion --bundle public/models [--out reports] [--samples 16] [--sequences 8]

- ACTOR first step, every locomotion label L (export/data/phases.LOCOMOTION) with real reference
  segments: `samples` motions of L at its default action length, against the real segments of L
  (test split; val, then train where the test split has none: the reference split is reported):
  foot skate ratio (foot_metrics.skate_of, gen / real) and ankle lift ratio (per motion, for each ankle
  its highest minus its lowest height, the larger of the two ankles; mean over motions; gen / real).
  Both also for the same motions after the page's finishing (export/finishing, all stages; the
  page's default view), columns "finished".
- 20-chip mixed timeline: `sequences` MultiAct rollouts (rollout.multiact, bundle ONNX models, default
  lengths) of 20 labels drawn uniformly, each different from the one before; for every locomotion chip
  after the first, the pelvis's horizontal travel over its action frames against the real speed of
  that label (mean travel / duration of its real segments) times the chip's duration; the ratio is
  sum(gen travel) / sum(real expected travel) over those chips, also per label.
Writes <out>/locomotion.json and <out>/locomotion.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from ..data.phases import LOCOMOTION
from . import foot_metrics
from .eval_data import load_eval_data
from .rollout import actor_step, multiact

FPS = 20.0
ANKLES = (7, 8)
CHIPS = 20


def ankle_lift(joints: np.ndarray) -> float:
    """(T, J, 3) -> the larger over both ankles of (highest - lowest) ankle height, m."""
    z = joints[:, list(ANKLES), 2]
    return float((z.max(0) - z.min(0)).max())


def travel(joints: np.ndarray) -> float:
    """(T, J, 3) -> horizontal pelvis displacement from the first to the last frame, m."""
    return float(np.linalg.norm(joints[-1, 0, :2] - joints[0, 0, :2]))


def real_reference(data, label_ids: list[int]) -> dict[int, dict]:
    """Per label id: the real segments' joints and their split (test, else val, else train)."""
    out = {}
    for split in ("test", "val", "train"):
        seg = data.segments(split)
        for k in label_ids:
            if k in out:
                continue
            sel = np.flatnonzero(seg.labels == k)
            if len(sel):
                out[k] = {"split": split, "joints": [seg.joints[i, :int(seg.lengths[i])] for i in sel[:64]]}
    return out


def _feet(joints: list[np.ndarray]) -> tuple[float, float]:
    """(T_i, J, 3) joints -> (foot skate m/s, mean ankle lift m)."""
    return foot_metrics.skate_of(joints, FPS), float(np.mean([ankle_lift(x) for x in joints]))


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("nan")


def evaluate(actor, macvae, labels: list[str], lengths: tuple[np.ndarray, np.ndarray], data, samples: int = 16,
             sequences: int = 8, seed: int = 0, finish=None) -> dict:
    """finish: the evaluation's finishing post-process (methods.find_finishing(), the page's clean-up), applied
    to each ACTOR motion as one step; None leaves the finished columns out."""
    gen = torch.Generator().manual_seed(seed)
    rng = np.random.default_rng(seed)
    loco = [k for k, x in enumerate(labels) if x in LOCOMOTION]
    ref = real_reference(data, loco)
    first = {}
    for k in loco:
        if k not in ref:
            continue
        n = int(lengths[1][k])
        motions = actor_step(actor, np.full(samples, k), np.full(samples, n), np.zeros(samples, np.int64), gen)
        sk_g, lift_g = _feet(data.joints_each(motions))
        sk_r, lift_r = _feet(ref[k]["joints"])
        first[labels[k]] = {"reference_split": ref[k]["split"], "skate_gen": sk_g, "skate_real": sk_r,
                            "skate_ratio": _ratio(sk_g, sk_r),
                            "ankle_lift_gen_m": lift_g, "ankle_lift_real_m": lift_r,
                            "ankle_lift_ratio": _ratio(lift_g, lift_r)}
        if finish is not None:
            rest, parents = np.asarray(data.rest_joints), list(data.parents)
            finished = [finish(m, [0], [0], rest, parents, {}) for m in motions]
            sk_f, lift_f = _feet(data.joints_each(finished))
            first[labels[k]].update({"skate_finished": sk_f, "skate_ratio_finished": _ratio(sk_f, sk_r),
                                     "ankle_lift_finished_m": lift_f, "ankle_lift_ratio_finished": _ratio(lift_f, lift_r)})
    seqs = np.zeros((sequences, CHIPS), np.int64)
    for i in range(sequences):
        seqs[i, 0] = rng.integers(len(labels))
        for s in range(1, CHIPS):
            d = rng.integers(len(labels) - 1)
            seqs[i, s] = d + (d >= seqs[i, s - 1])
    longs = multiact(actor, macvae, seqs, lengths[0], lengths[1], gen, style=0)
    speed = {k: float(np.mean([travel(x) / max(len(x) - 1, 1) for x in v["joints"]])) * FPS for k, v in ref.items()}
    per: dict[str, list[float]] = {}
    g_sum = r_sum = 0.0
    for lm in longs:
        j, ln = data.joints([lm.frames])
        jj = j[0, :int(ln[0])]
        for sp in lm.steps[1:]:
            if sp.label not in speed or sp.end - sp.action_start < 2:
                continue
            gt = travel(jj[sp.action_start:sp.end])
            rt = speed[sp.label] * (sp.end - sp.action_start - 1) / FPS
            g_sum, r_sum = g_sum + gt, r_sum + rt
            per.setdefault(labels[sp.label], [0.0, 0.0])
            per[labels[sp.label]][0] += gt
            per[labels[sp.label]][1] += rt
    timeline = {"chips": int(sum(1 for lm in longs for sp in lm.steps[1:] if sp.label in speed)),
                "travel_ratio": g_sum / r_sum if r_sum > 0 else float("nan"),
                "per_label_ratio": {k: v[0] / v[1] for k, v in sorted(per.items()) if v[1] > 0},
                "real_speed_m_s": {labels[k]: v for k, v in sorted(speed.items())}}
    return {"actor_first_step": first, "timeline": timeline, "samples": samples, "sequences": sequences}


def to_markdown(r: dict, bundle: str) -> str:
    md = ["# Locomotion: does a walk step and travel? (python -m export locomotion)", "",
          f"Bundle: {bundle}. Module docstring of export/evaluation/locomotion.py for the definitions.", "",
          f"## ACTOR first step ({r['samples']} samples per label)", "",
          "| label | reference | skate gen (m/s) | skate real | skate ratio | ankle lift gen (cm) | real | ratio | "
          "skate ratio, finished | ankle lift ratio, finished |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for lab, x in r["actor_first_step"].items():
        fin = (f"{x['skate_ratio_finished']:.2f} | {x['ankle_lift_ratio_finished']:.2f}" if "skate_ratio_finished" in x else "- | -")
        md.append(f"| {lab} | {x['reference_split']} | {x['skate_gen']:.3f} | {x['skate_real']:.3f} | {x['skate_ratio']:.2f} | "
                  f"{100 * x['ankle_lift_gen_m']:.1f} | {100 * x['ankle_lift_real_m']:.1f} | {x['ankle_lift_ratio']:.2f} | {fin} |")
    t = r["timeline"]
    md += ["", f"## 20-chip mixed timeline ({r['sequences']} sequences, {t['chips']} locomotion chips after the first)", "",
           f"Pelvis travel over the locomotion chips vs real speed x duration: **{t['travel_ratio']:.3f}**.", "",
           "| label | travel ratio | real speed (m/s) |", "|---|---|---|"]
    for lab, v in t["per_label_ratio"].items():
        md.append(f"| {lab} | {v:.3f} | {t['real_speed_m_s'].get(lab, float('nan')):.2f} |")
    return "\n".join(md) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export locomotion", description=__doc__.splitlines()[0])
    ap.add_argument("--bundle", default="public/models")
    ap.add_argument("--corpus", default=None)
    ap.add_argument("--out", default="reports")
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--sequences", type=int, default=8)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-finished", action="store_true", help="leave out the finished columns")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    from .methods import find_finishing
    from .variants import OnnxModel, bundle_models
    manifest = json.loads((Path(args.bundle) / "manifest.json").read_text())
    models = {k: OnnxModel(p, cfg, args.threads) for k, (p, cfg) in bundle_models(args.bundle).items()}
    dl = manifest["default_lengths"]
    labels = manifest["labels"]
    lengths = (np.array([dl[x]["transition"] for x in labels], np.int64), np.array([dl[x]["action"] for x in labels], np.int64))
    data = load_eval_data(args.corpus)
    r = evaluate(models["actor"], models["macvae"], labels, lengths, data, args.samples, args.sequences,
                 finish=None if args.no_finished else find_finishing())  # None where export/finishing is absent
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "locomotion.json").write_text(json.dumps(r, indent=1, sort_keys=True) + "\n")
    (out / "locomotion.md").write_text(to_markdown(r, args.bundle))
    print(to_markdown(r, args.bundle))
    return 0
