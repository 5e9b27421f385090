"""The evaluation harness (DESIGN §7, issue #14): what a viewer sees, on honest samples.

    python -m export evaluate [--bundle public/models | --runs runs] [--recognizer runs/recognizer/recognizer.pt]
        [--corpus DIR] [--out reports] [--reps N] [--budget-minutes M] [--threads T] [--quick] [--no-finish]

Models: with --bundle, MACVAE and ACTOR are the bundle's ONNX files (variants.OnnxModel, config
and default lengths from its manifest); otherwise checkpoints under --runs/<name>/ (actor, macvae and
the ablations macvae_zero_canon, macvae_prevnet_all, macvae_shared_latent; absent ones are left out).
The recognizer is always a checkpoint (recognizer.py, trained on crops of 5+ frames).

Samples: the TEST split (by take, export/data/take_split.py), real clips only, one sample per DISTINCT
boundary. Sections (each a module; keys in reports/eval.json, flat, each value [mean, low, high] over
repetitions, 95% t-interval, or a list of such per long-term step):
- boundaries: seams (jump, velocity mismatch, freeze ratio), FlowMDM peak jerk / AUJ, transition
  and action FID against disjoint real halves with their noise floors, action top-1;
- label_fidelity: top-1 against a requested label that differs from the previous one, per category and
  per label; ACTOR's first step per label;
- long_term: 20 steps changing the label every step: top-1, foot height, penetration, skate, jump.
Methods: methods.py (MACVAE variants, actor_interp, hold, inertialized, `<m>+finish` when
export/finishing exists). reports/eval.md, reports/eval/*.png: report.py.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from .eval_data import EvalData
from .recognize import Recognize
from .settings import QUICK, SHARES, Settings

MACVAE_NAMES = ("macvae", "macvae_zero_canon", "macvae_prevnet_all", "macvae_shared_latent")
CHECKPOINT_NAMES = ("ckpt.pt", "last.pt", "model.pt", "best.pt")
FINISHED = ("macvae", "actor_interp")  # methods that get a `+finish` row when export/finishing exists


def trained_window_labels(data: EvalData, pairs_seen: list | None = None) -> dict:
    """Labels that are S_c / S_p of some training window: from the manifest's pairs_seen (what the bundle
    was trained on) or the corpus's train windows."""
    if pairs_seen is not None:
        nxt = {p["next"] for p in pairs_seen}
        prv = {p["prev"] for p in pairs_seen}
        src = "manifest pairs_seen"
    else:
        w = data.windows["train"]
        nxt = {data.labels[k] for k in w.action.tolist()}
        prv = {data.labels[k] for k in w.prev_action.tolist()}
        src = "corpus train windows"
    return {"source": src, "never_next": [x for x in data.labels if x not in nxt],
            "never_prev": [x for x in data.labels if x not in prv]}


def run(data: EvalData, recognizer, models: dict, settings: Settings, log=print, post: dict | None = None,
        lengths: tuple[np.ndarray, np.ndarray] | None = None, pairs_seen: list | None = None) -> dict:
    """All sections. models: name -> model ('actor' and the MACVAE variants present); post: method name
    ('<m>+finish') -> post-process; lengths: per-label (transition, action) lengths (default: the
    train windows' means)."""
    from .boundaries import Context, boundary_section
    from .collect import Collector
    from .label_fidelity import label_section
    from .long_term import long_term_section
    from .methods import Generators
    from .real_reference import RealReference
    from .report import checks

    t0 = time.time()
    for name, model in models.items():
        if list(model.config.labels) != list(data.labels):
            raise ValueError(f"evaluate: {name} labels {list(model.config.labels)} differ from the corpus labels "
                             f"{list(data.labels)}")
    fps = float(recognizer.config.fps)
    gens = Generators(models, np.asarray(data.rest_joints), list(data.parents), dict(post or {}))
    methods = gens.methods()
    lengths = lengths if lengths is not None else data.mean_lengths("train")
    ref = RealReference.build(data, fps)
    ctx = Context(data, Recognize(recognizer, data), gens, ref, fps, np.random.default_rng(settings.seed),
                  torch.Generator().manual_seed(settings.seed), settings.reps, log,
                  settings.budget_minutes * 60, t0)
    tw = trained_window_labels(data, pairs_seen)
    ctx.trained_next = [x for x in data.labels if x not in tw["never_next"]]
    log(f"evaluate: methods {methods}; real reference in {time.time() - t0:.0f}s")
    col = Collector()
    meta = {"boundaries": boundary_section(ctx, methods, col, SHARES["boundaries"])}
    meta["labels"] = label_section(ctx, methods, lengths, col, SHARES["labels"])
    meta["long_term"] = long_term_section(ctx, methods, lengths, col, settings.long_steps, settings.long_sequences,
                                          SHARES["long_term"])
    res = col.triples()
    res["meta"] = {"settings": asdict(settings), "labels": list(data.labels), "methods": methods, "fps": fps,
                   "sections": meta, "feature_dim": int(recognizer.config.feature_dim),
                   "reference": {"jerk_in_clip_mean": ref.jerk_mean, "jerk_junction_mean": float(ref.jerk_junction.mean())
                                 if len(ref.jerk_junction) else None, "in_clip_stencils": int(len(ref.jerk_in_clip)),
                                 "junction_stencils": int(len(ref.jerk_junction)), "skate": ref.skate,
                                 "foot_height": ref.foot_height},
                   "lengths": {data.labels[k]: [int(a), int(b)] for k, (a, b) in enumerate(zip(*lengths))},
                   "trained_window_labels": tw,
                   "windows": {s: len(w) for s, w in data.windows.items()}, "seconds": time.time() - t0,
                   "source": data.source}
    res["checks"] = checks(res)
    return res


def find_checkpoint(folder: Path) -> Path | None:
    for n in CHECKPOINT_NAMES:
        if (folder / n).is_file():
            return folder / n
    pts = sorted(folder.glob("*.pt")) if folder.is_dir() else []
    return pts[-1] if pts else None


def load_models(args) -> tuple[dict, dict, tuple | None, list | None]:
    """(models, where each came from, per-label lengths or None, manifest pairs_seen or None)."""
    if args.bundle:
        from .variants import OnnxModel, bundle_models
        manifest = json.loads((Path(args.bundle) / "manifest.json").read_text())
        models, used = {}, {}
        for kind, (path, cfg) in bundle_models(args.bundle).items():
            models[kind] = OnnxModel(path, cfg, args.threads)
            used[kind] = str(path)
        labels = manifest["labels"]
        dl = manifest["default_lengths"]
        lengths = (np.array([dl[x]["transition"] for x in labels], np.int64), np.array([dl[x]["action"] for x in labels], np.int64))
        return models, used, lengths, manifest.get("pairs_seen")
    from ..models import load_checkpoint
    models, used = {}, {}
    for name in ("actor", *MACVAE_NAMES):
        ck = find_checkpoint(Path(args.runs) / name)
        if ck is None:
            print(f"evaluate: no checkpoint under {Path(args.runs) / name}; {name} left out")
            continue
        models[name], _ = load_checkpoint(str(ck))
        used[name] = str(ck)
    return models, used, None, None


def main(argv: list[str] | None = None) -> None:
    from .eval_data import load_eval_data
    from .methods import find_finishing
    from .report import write_report
    from .recognizer import load_recognizer, recognizer_path

    ap = argparse.ArgumentParser(prog="python -m export evaluate", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 repetitions, 4 long-term steps of 6 sequences")
    ap.add_argument("--corpus", default=None)
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--bundle", default=None, help="evaluate this bundle's ONNX models (e.g. public/models)")
    ap.add_argument("--recognizer", default=None, help="default: <runs>/recognizer/recognizer.pt")
    ap.add_argument("--out", default="reports")
    ap.add_argument("--reps", type=int, default=None)
    ap.add_argument("--budget-minutes", type=float, default=None)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-finish", action="store_true", help="leave out the <method>+finish rows")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    settings = Settings(**asdict(QUICK)) if args.quick else Settings()
    if args.reps:
        settings.reps = args.reps
    if args.budget_minutes is not None:
        settings.budget_minutes = args.budget_minutes
    rec_path = recognizer_path(args.recognizer, args.runs)
    recognizer, _ = load_recognizer(rec_path)
    models, used, lengths, pairs_seen = load_models(args)
    finish = None if args.no_finish else find_finishing()
    post = {f"{m}+finish": finish for m in FINISHED} if finish is not None else {}
    if finish is None:
        print("evaluate: no export/finishing (or --no-finish): the <method>+finish rows are left out")
    data = load_eval_data(args.corpus)
    res = run(data, recognizer, models, settings, post=post, lengths=lengths, pairs_seen=pairs_seen)
    res["meta"].update(models=used, recognizer_file=str(rec_path), finishing=finish is not None,
                       command=("python -m export evaluate " + " ".join(argv)) if argv is not None
                       else "python -m export evaluate " + " ".join(sys.argv[1:]))
    summary = rec_path.parent / "summary.json"
    if summary.is_file():
        res["meta"]["recognizer"] = json.loads(summary.read_text())
    write_report(res, Path(args.out))
    for c in res["checks"].values():
        print(("PASS" if c["pass"] else "FAIL" if c["pass"] is not None else "N/A "), c["text"], c["value"], c["threshold"])
    print(f"evaluate: wrote {args.out}/eval.json and eval.md in {res['meta']['seconds'] / 60:.1f} min")
