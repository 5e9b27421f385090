"""A model folder from a MACVAE (and optionally an ACTOR) trained on a BABEL corpus, for the page.

    python -m export bundle --macvae runs/babel/ckpt.pt --corpus export/.cache/babel_corpus \
        --out public/models/babel [--actor runs/babel_actor/ckpt.pt]
    (then open the page with ?model=models/babel/)

(`python -m export bundle` comes here when the corpus's build_info says source "babel".)
The manifest (docs/contracts.md) has the corpus's BABEL labels (and their official ids in
`babel_label_ids`), default lengths from BABEL's training windows, `pairs_seen` from the windows the
checkpoint was trained on (its saved record; else the corpus's training windows), the neutral pose
from the training data (the medoid standing frame: `stand` segments where there are any), and
`body: null`: the motion is relative to the SMPL-H rest, so the page asks for the user's SMPL-H
(Load SMPL-H...) as it does for the converted official model; nothing licensed is written. The
folder is derived from BABEL / AMASS: keep it out of the repository (public/models/babel/ is
git-ignored).
"""

from __future__ import annotations

import argparse
import json
import os

from ..data.corpus_data import load_corpus
from ..paths import sha256_file
from . import bundle as bundle_mod
from . import onnx_export

LICENSE = ("Trained by the user on BABEL labels of AMASS motion (SMPL-H): the BABEL, AMASS and SMPL-H "
           "licences apply to this model and to any SMPL-H body used to show it; none of those files is "
           "shipped with MultiAct Web. Code: MultiAct Web (MIT).")
ATTRIBUTION = ("MultiAct (T. Lee, G. Moon, K. M. Lee, AAAI 2023), re-implemented by MultiAct Web; BABEL "
               "(Punnakkal et al., CVPR 2021); AMASS (Mahmood et al., ICCV 2019); SMPL-H (MPI).")


def babel_stats(corpus_path: str, macvae_ckpt: str) -> tuple[bundle_mod.BundleStats, dict]:
    """(manifest statistics, the corpus's BABEL label ids) of a BABEL corpus and the checkpoint."""
    c = load_corpus(corpus_path)
    if c.info.get("source") != "babel":
        raise ValueError(f"babel_bundle: {corpus_path} is not a BABEL corpus (build_info source "
                         f"{c.info.get('source')!r}; build one with `python -m export babel-corpus`)")
    wins = [c.windows[i] for i in c.window_indices("train")]
    if not wins:
        raise ValueError(f"babel_bundle: {corpus_path} has no training windows")
    lengths = bundle_mod.label_lengths(c, wins)
    stand = c.segment_indices("train", label="stand") if "stand" in c.labels else []
    neutral = bundle_mod.medoid_middle_frame(c, stand or c.segment_indices("train"))
    from ..models import read_checkpoint  # pairs_seen from the checkpoint's own training record
    data = read_checkpoint(macvae_ckpt).get("data") or {}
    if data.get("pairs"):
        pairs = bundle_mod.pairs_seen(data["pairs"], data.get("pairs_synthetic") or {})
        n_train = int(data.get("train_examples", len(wins)))
    else:
        counts: dict[str, int] = {}
        for w in wins:
            counts[f"{w['label_p']}|{w['label_c']}"] = counts.get(f"{w['label_p']}|{w['label_c']}", 0) + 1
        pairs, n_train = bundle_mod.pairs_seen(counts, {}), len(wins)
    kinds: dict[str, int] = {}
    for w in wins:
        kinds[w["kind"]] = kinds.get(w["kind"], 0) + 1
    trained_on = (f"BABEL action labels of AMASS motion (SMPL-H) at 20 fps, trained with MultiAct Web: MACVAE "
                  f"on {n_train} training windows [S_p, T, S_c] of BABEL train.json (corpus windows by kind: "
                  f"{', '.join(f'{k} {v}' for k, v in sorted(kinds.items()))}; 'transition' = T is BABEL's "
                  f"own transition segment), {len(c.labels)} labels"
                  f"{' (label_over_twenty)' if c.info.get('label_over_twenty') else ''}")
    stats = bundle_mod.BundleStats(list(c.labels), list(c.styles), lengths, pairs, neutral.double().tolist(),
                                   trained_on)
    stats.validate()
    return stats, dict(c.info.get("babel_ids") or {})


def write_babel_bundle(out_dir: str, macvae_ckpt: str, corpus_path: str, actor_ckpt: str | None = None,
                       bundle_id: str = "multiact-babel", fast: bool = True) -> dict:
    """Export the checkpoint(s) to ONNX (parity-checked against PyTorch) and write manifest.json."""
    from ..models import load_checkpoint
    stats, babel_ids = babel_stats(corpus_path, macvae_ckpt)
    os.makedirs(out_dir, exist_ok=True)
    entries = []
    for kind, ckpt in (("macvae", macvae_ckpt), ("actor", actor_ckpt)):
        if ckpt is None:
            continue
        model, cfg = load_checkpoint(ckpt)
        if cfg.kind != kind:
            raise ValueError(f"babel_bundle: {ckpt} holds a {cfg.kind} model, expected {kind}")
        if list(cfg.labels) != stats.labels:
            raise ValueError(f"babel_bundle: {ckpt} labels {list(cfg.labels)[:5]}... are not the corpus's "
                             f"{stats.labels[:5]}...: it was trained on another corpus")
        path = os.path.join(out_dir, f"{kind}.onnx")
        graph = model
        if fast:
            from .fast_attention import fast_model
            graph = fast_model(model).eval()
        onnx_export.export(graph, path)
        err = onnx_export.parity(model, path, batches=(1, 3))
        if err > 1e-4:
            raise RuntimeError(f"babel_bundle: {kind} ONNX differs from PyTorch by {err}")
        entries.append(bundle_mod.model_entry(path, cfg, f"{kind}.onnx"))
    m = {
        "format": bundle_mod.FORMAT, "version": bundle_mod.VERSION, "id": bundle_id, "fps": 20, "window": 120,
        "labels": stats.labels, "styles": [],  # BABEL has no styles (the models' style input is 0)
        "default_lengths": stats.default_lengths,
        "pairs_seen": stats.pairs_seen, "neutral_pose": [float(x) for x in stats.neutral_pose],
        "trained_on": stats.trained_on, "license": LICENSE, "attribution": ATTRIBUTION,
        "body": None,  # the user's SMPL-H (the page's Load SMPL-H...); the CC0 body stands in until then
        "babel_label_ids": {name: babel_ids[name] for name in stats.labels if name in babel_ids},
        "models": entries,
    }
    path = os.path.join(out_dir, "manifest.json")
    with open(path, "w") as f:
        json.dump(m, f, indent=1)
        f.write("\n")
    for e in entries:  # the files are what the manifest says
        p = os.path.join(out_dir, e["file"])
        if sha256_file(p) != e["sha256"] or os.path.getsize(p) != e["bytes"]:
            raise RuntimeError(f"babel_bundle: {p} does not match its manifest entry")
    return m


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export babel-bundle", description=__doc__.split("\n")[0])
    ap.add_argument("--macvae", required=True)
    ap.add_argument("--actor")
    ap.add_argument("--corpus", required=True, help="the BABEL corpus the checkpoint trained on")
    ap.add_argument("--out", default="public/models/babel")
    ap.add_argument("--id", default="multiact-babel")
    ap.add_argument("--plain", action="store_true", help="export the plain decoder instead of the fast form")
    args = ap.parse_args(argv)
    m = write_babel_bundle(args.out, args.macvae, args.corpus, args.actor, args.id, not args.plain)
    print(f"wrote {os.path.join(args.out, 'manifest.json')} (BABEL, body null: the user's SMPL-H) with "
          f"{len(m['labels'])} labels, {len(m['pairs_seen'])} pairs, models {[e['file'] for e in m['models']]}")
