"""The model bundle: ONNX files + public/models/manifest.json (docs/contracts.md, "Model bundle").

    python -m export bundle --macvae runs/macvae/ckpt.pt --actor runs/actor/ckpt.pt \
        --corpus export/.cache/corpus [--out public/models] [--fixtures tests/fixtures]
    python -m export bundle --dev export/.cache/devbundle     # untrained pair for wiring the page
    python -m export bundle --replace actor --actor runs/actor/ckpt.pt [--out public/models]
        # one model of an existing bundle from a new checkpoint; the other model, the body and the
        # corpus statistics stay as they are (replace_model)
    (a BABEL-trained checkpoint: python -m export babel-bundle, export/onnx/babel_bundle.py)

Corpus statistics (default lengths per label, (prev, next) pairs with counts, the neutral pose) come
from the TRAINING split only (bundle_stats); sha256 and byte sizes are computed from the files written.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
from dataclasses import dataclass

import numpy as np
import onnx

from ..paths import sha256_file
from . import onnx_export

FORMAT, VERSION = "multiact-manifest", 1
LICENSE = "CC BY-NC 4.0"
ATTRIBUTION = ("Kobayashi, Liao, Inoue, Yojima, Takahashi. Motion Capture Dataset for Practical Use of "
               "AI-based Motion Editing and Stylization. arXiv:2306.08861, 2023. Bandai Namco Research Inc. "
               "Licensed CC BY-NC 4.0 (non-commercial use, with attribution); the bundled models are "
               "trained on it and carry the same terms.")
BODY_LICENSE = "CC0-1.0"
_DTYPES = {onnx.TensorProto.FLOAT: "float32", onnx.TensorProto.INT64: "int64"}


@dataclass
class BundleStats:
    """What the manifest says about the training data."""
    labels: list[str]
    styles: list[str]
    default_lengths: dict[str, dict[str, int]]   # label -> {transition, action}
    pairs_seen: list[dict]                       # [{prev, next, count}]
    neutral_pose: list[float]                    # 315
    trained_on: str

    def validate(self) -> None:
        where = "bundle.BundleStats"
        if len(self.neutral_pose) != 315 or not np.all(np.isfinite(self.neutral_pose)):
            raise ValueError(f"{where}: neutral_pose must be 315 finite numbers, got {len(self.neutral_pose)}")
        missing = [lab for lab in self.labels if lab not in self.default_lengths]
        if missing:
            raise ValueError(f"{where}: default_lengths lacks labels {missing}")
        for lab, d in self.default_lengths.items():
            if not (isinstance(d.get("transition"), int) and isinstance(d.get("action"), int)
                    and 0 <= d["transition"] <= 112 and 1 <= d["action"] <= 120):
                raise ValueError(f"{where}: default_lengths[{lab!r}] = {d} is not integer transition "
                                 "in [0, 112] and action in [1, 120]")
        for p in self.pairs_seen:
            if p["prev"] not in self.labels or p["next"] not in self.labels or int(p["count"]) < 0:
                raise ValueError(f"{where}: bad pairs_seen entry {p}")


def onnx_io(path: str) -> tuple[list[dict], list[dict]]:
    """Input/output specs read from the ONNX graph: [{name, dtype, shape}], dynamic dims as "B"."""
    g = onnx.load(path, load_external_data=False).graph

    def spec(v) -> dict:
        t = v.type.tensor_type
        dims = [d.dim_value if d.HasField("dim_value") else "B" for d in t.shape.dim]
        return {"name": v.name, "dtype": _DTYPES.get(t.elem_type, str(t.elem_type)), "shape": dims}

    return [spec(v) for v in g.input], [spec(v) for v in g.output]


def model_entry(onnx_path: str, config, file_name: str) -> dict:
    inputs, outputs = onnx_io(onnx_path)
    return {"kind": config.kind, "file": file_name, "sha256": sha256_file(onnx_path),
            "bytes": os.path.getsize(onnx_path), "latent": config.latent, "config": config.to_dict(),
            "inputs": inputs, "outputs": outputs}


def build_manifest(bundle_id: str, models: list[tuple[str, object, str]], stats: BundleStats,
                   body_path: str, body_file: str = "body.bin") -> dict:
    """models: [(onnx_path, config, file name in the bundle)]; body_path: the body.bin to describe."""
    stats.validate()
    if not os.path.isfile(body_path):
        raise FileNotFoundError(f"bundle.build_manifest: body asset {body_path!r} is missing "
                                "(build it with `python -m export body`)")
    for _, cfg, name in models:
        if list(cfg.labels) != list(stats.labels):
            raise ValueError(f"bundle.build_manifest: {name} labels {list(cfg.labels)} differ from the "
                             f"manifest labels {stats.labels}")
    return {
        "format": FORMAT, "version": VERSION, "id": bundle_id, "fps": 20, "window": 120,
        "labels": list(stats.labels), "styles": list(stats.styles),
        "default_lengths": stats.default_lengths, "pairs_seen": stats.pairs_seen,
        "neutral_pose": [float(x) for x in stats.neutral_pose],
        "trained_on": stats.trained_on, "license": LICENSE, "attribution": ATTRIBUTION,
        "body": {"file": body_file, "sha256": sha256_file(body_path), "bytes": os.path.getsize(body_path),
                 "license": BODY_LICENSE},
        "models": [model_entry(p, cfg, name) for p, cfg, name in models],
    }


def write_manifest(out_dir: str, manifest: dict) -> str:
    path = os.path.join(out_dir, "manifest.json")
    with open(path, "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    return path


def check_manifest(out_dir: str) -> list[str]:
    """Problems with manifest.json in out_dir: files missing or sha256/bytes not matching."""
    with open(os.path.join(out_dir, "manifest.json")) as f:
        m = json.load(f)
    problems = []
    for entry, what in [(m["body"], "body")] + [(e, e["kind"]) for e in m["models"]]:
        p = os.path.join(out_dir, entry["file"])
        if not os.path.isfile(p):
            problems.append(f"{what}: {entry['file']} missing")
            continue
        if os.path.getsize(p) != entry["bytes"]:
            problems.append(f"{what}: {entry['file']} is {os.path.getsize(p)} bytes, manifest says {entry['bytes']}")
        if sha256_file(p) != entry["sha256"]:
            problems.append(f"{what}: {entry['file']} sha256 differs from the manifest")
    return problems


def standing_frame(pelvis_height: float) -> list[float]:
    """An upright rest-pose frame facing world -Y (R0 = Rx(+90 deg)), pelvis at (0, 0, h)."""
    f = np.zeros(315)
    f[0:6] = [1, 0, 0, 0, 0, -1]      # rows of Rx(90): [1,0,0], [0,0,-1], [0,1,0]
    f[6:312] = np.tile([1, 0, 0, 0, 1, 0], 51)
    f[312:315] = [0, 0, pelvis_height]
    return f.tolist()


MAX_DEFAULT_ACTION = 80   # frames: leaves >= 30 frames of S_p beside the transition in the window


def bundle_stats(corpus_path: str, window_kind: str | None = None) -> BundleStats:
    """Manifest statistics from the corpus TRAINING split (docs/corpus_format.md).

    default_lengths[label]: transition = mean len_t of the training windows whose S_c has that label
    (all windows' mean when none), action = mean len_c of those windows, or else the mean length of the
    label's training segments; rounded, action clipped to [10, MAX_DEFAULT_ACTION].
    pairs_seen: (label_p, label_c) counts over the training windows (mirrored copies included).
    neutral_pose: the medoid of the middle frames of the training `stand` segments (not mirrored),
    face-front canonicalized about itself with its height kept.
    window_kind: only windows of that corpus kind ("phase" | "junction"; None = all) count, e.g.
    "phase" for models trained on a corpus build that had no junction windows yet."""
    from ..data.corpus_data import load_corpus
    c = load_corpus(corpus_path)
    widx = c.window_indices("train", kind=window_kind) if window_kind else c.window_indices("train")
    wins = [c.windows[i] for i in widx]
    if not wins:
        raise ValueError(f"bundle.bundle_stats: {corpus_path} has no training windows")
    lengths = label_lengths(c, wins)
    counts: dict[tuple[str, str], int] = {}
    for w in wins:
        counts[(w["label_p"], w["label_c"])] = counts.get((w["label_p"], w["label_c"]), 0) + 1
    pairs = [{"prev": p, "next": n, "count": k} for (p, n), k in sorted(counts.items())]
    stand = c.segment_indices("train", mirrored=False, label="stand")
    if not stand:
        raise ValueError(f"bundle.bundle_stats: {corpus_path} has no training 'stand' segment")
    neutral = medoid_middle_frame(c, stand)
    n_train = len(wins)
    n_segs = len(c.segment_indices("train"))
    trained_on = (f"Bandai-Namco-Research-Motiondataset 1 and 2 (CC BY-NC 4.0), retargeted to the CC0 "
                  f"MakeHuman body at 20 fps: {n_train} training windows [S_p, T, S_c] (MACVAE) and "
                  f"{n_segs} single-action segments (ACTOR), mirrored copies included")
    return BundleStats(list(c.labels), list(c.styles), lengths, pairs, neutral.double().tolist(), trained_on)


def label_lengths(c, wins: list[dict]) -> dict[str, dict[str, int]]:
    """default_lengths (bundle_stats' rule) of every corpus label from the training windows `wins`."""
    all_t = float(np.mean([w["len_t"] for w in wins]))
    lengths = {}
    for lab in c.labels:
        mine = [w for w in wins if w["label_c"] == lab]
        trans = float(np.mean([w["len_t"] for w in mine])) if mine else all_t
        if mine:
            act = float(np.mean([w["len_c"] for w in mine]))
        else:
            segs = [c.segments[i]["length"] for i in c.segment_indices("train", label=lab)]
            act = float(np.mean(segs)) if segs else float(np.mean([w["len_c"] for w in wins]))
        lengths[lab] = {"transition": int(round(trans)), "action": int(np.clip(round(act), 10, MAX_DEFAULT_ACTION))}
    return lengths


def medoid_middle_frame(c, segment_ids: list[int]) -> "torch.Tensor":
    """The medoid (joint rotations) of the middle frames of these segments, face-front canonicalized
    about itself with its height kept, (315,)."""
    import torch

    from ..training.examples import canonical_segments
    mids = []
    for i in segment_ids:
        seg = c.segment(i)
        mids.append(seg.motion[len(seg.motion) // 2])
    mids = torch.from_numpy(np.stack(mids))  # (S, 315)
    canon = canonical_segments(mids[:, None, :], torch.ones(len(mids), dtype=torch.long))[:, 0]  # (S, 315)
    d = torch.cdist(canon[:, 6:312], canon[:, 6:312]).sum(1)
    return canon[int(torch.argmin(d))]


def _training_record(ckpt: str) -> dict:
    """What a checkpoint was trained on: its saved 'data' record, else the run log's start event."""
    from ..models import read_checkpoint
    rec = dict(read_checkpoint(ckpt).get("data") or {})
    log = os.path.join(os.path.dirname(ckpt), "log.txt")
    if "train_examples" not in rec and os.path.isfile(log):
        with open(log) as f:
            start = next((json.loads(x) for x in f if '"event": "start"' in x), {})
        if "train" in start:
            rec["train_examples"] = int(start["train"])
    return rec


def pairs_seen(real: dict[str, int], synthetic: dict[str, int]) -> list[dict]:
    """Manifest pairs_seen from the training record's "prev|next" counts: {prev, next, count, real,
    synthetic}, count = real + synthetic windows (synthetic: spliced transitions, export/data/extra_windows.py).
    The page says "learned from real transitions" where real > 0, "learned from synthesized transitions"
    where only synthetic > 0 (manifests without the two fields: count is real)."""
    out = []
    for k in sorted(set(real) | set(synthetic)):
        prev, nxt = k.split("|")
        r, s = int(real.get(k, 0)), int(synthetic.get(k, 0))
        out.append({"prev": prev, "next": nxt, "count": r + s, "real": r, "synthetic": s})
    return out


def with_training_record(stats: BundleStats, macvae_ckpt: str, actor_ckpt: str) -> BundleStats:
    """pairs_seen and trained_on from what the checkpoints record about their training data (when
    they do), so a corpus rebuilt after training does not misdescribe the models."""
    mac, act = _training_record(macvae_ckpt), _training_record(actor_ckpt)
    pairs = stats.pairs_seen
    if mac.get("pairs"):
        pairs = pairs_seen(mac["pairs"], mac.get("pairs_synthetic") or {})
    trained_on = stats.trained_on
    if "train_examples" in mac and "train_examples" in act:
        trained_on = (f"Bandai-Namco-Research-Motiondataset 1 and 2 (CC BY-NC 4.0), retargeted to the CC0 "
                      f"MakeHuman body at 20 fps: MACVAE on {mac['train_examples']} training windows "
                      f"[S_p, T, S_c], ACTOR on {act['train_examples']} single-action training crops "
                      "(mirrored copies included)")
    out = BundleStats(stats.labels, stats.styles, stats.default_lengths, pairs, stats.neutral_pose, trained_on)
    out.validate()
    return out


def write_dev_bundle(out_dir: str, body_path: str) -> dict:
    """An UNTRAINED model pair with the dataset's label and style names, to wire the page."""
    import torch

    from ..models import MACVAE, Actor, ActorConfig, MACVAEConfig
    labels = ["walk", "run", "bow", "bye", "kick", "punch", "wave-both-hands", "raise-up-right-hand"]
    styles = ["normal", "happy", "angry", "tired"]
    torch.manual_seed(0)
    mac = MACVAE(MACVAEConfig(labels=labels, styles=styles, use_style=True))
    act = Actor(ActorConfig(labels=labels, styles=styles, use_style=True))
    os.makedirs(out_dir, exist_ok=True)
    mp, ap = os.path.join(out_dir, "macvae.onnx"), os.path.join(out_dir, "actor.onnx")
    onnx_export.export(mac, mp)
    onnx_export.export(act, ap)
    shutil.copyfile(body_path, os.path.join(out_dir, "body.bin"))
    stats = BundleStats(labels, styles, {lab: {"transition": 8, "action": 60} for lab in labels},
                        [], standing_frame(0.95), "UNTRAINED dev bundle (random weights): for wiring only")
    m = build_manifest("dev-untrained", [(ap, act.config, "actor.onnx"), (mp, mac.config, "macvae.onnx")],
                       stats, os.path.join(out_dir, "body.bin"))
    write_manifest(out_dir, m)
    for kind, model, path in (("macvae", mac, mp), ("actor", act, ap)):
        onnx_export.write_fixture(model, path, os.path.join(out_dir, f"{kind}_step.json"))
    return m


def _export_checked(model, kind: str, path: str, fast: bool, shown: str | None = None) -> float:
    """Export `model` to `path` (its exact fast form with `fast`) and check it against the plain PyTorch
    model (batches 1, 3, 1, 3); raises past 1e-4. Prints the file as `shown` (default `path`)."""
    graph = model
    if fast:
        from .fast_attention import fast_model
        graph = fast_model(model).eval()
    onnx_export.export(graph, path)
    err = onnx_export.parity(model, path, batches=(1, 3, 1, 3))
    if err > 1e-4:
        raise RuntimeError(f"bundle: {kind} ONNX differs from PyTorch by {err}")
    print(f"{shown or path}: {os.path.getsize(path)} bytes, {'fast' if fast else 'plain'} graph, "
          f"parity vs plain PyTorch {err:.2e} (batches 1, 3, 1, 3)")
    return err


def write_bundle(out_dir: str, macvae_ckpt: str, actor_ckpt: str, stats: BundleStats, body_path: str,
                 fixtures_dir: str | None, bundle_id: str, fast: bool = True) -> dict:
    """Export both checkpoints, write the manifest and the parity fixtures.

    fast: export the exact fast decoder form (export/onnx/fast_attention.py, same weights); parity and the
    fixtures are always taken against the PLAIN PyTorch model."""
    from ..models import load_checkpoint
    os.makedirs(out_dir, exist_ok=True)
    entries, loaded = [], []
    for kind, ckpt in (("actor", actor_ckpt), ("macvae", macvae_ckpt)):
        model, cfg = load_checkpoint(ckpt)
        if cfg.kind != kind:
            raise ValueError(f"bundle: {ckpt} holds a {cfg.kind} model, expected {kind}")
        path = os.path.join(out_dir, f"{kind}.onnx")
        _export_checked(model, kind, path, fast)
        entries.append((path, cfg, f"{kind}.onnx"))
        loaded.append((kind, model, path))
    body_in_bundle = os.path.join(out_dir, "body.bin")
    if os.path.abspath(body_path) != os.path.abspath(body_in_bundle):
        shutil.copyfile(body_path, body_in_bundle)
    stats = with_training_record(stats, macvae_ckpt, actor_ckpt)
    m = build_manifest(bundle_id, entries, stats, body_in_bundle)
    write_manifest(out_dir, m)
    if fixtures_dir:
        for kind, model, path in loaded:
            onnx_export.write_fixture(model, path, os.path.join(fixtures_dir, f"{kind}_step.json"))
    problems = check_manifest(out_dir)
    if problems:
        raise RuntimeError(f"bundle: manifest check failed: {problems}")
    return m


def replace_model(out_dir: str, kind: str, ckpt: str, fixtures_dir: str | None, fast: bool = True) -> dict:
    """Re-export the bundle's `kind` model ("actor" or "macvae") from `ckpt` and keep everything else:
    the other ONNX file, the body, the statistics and the id. The manifest's entry for `kind` is
    rewritten from the new file (sha256, bytes, config, inputs, outputs); with a MACVAE, pairs_seen
    follows its training record; trained_on's count for that model follows it too. The new model must
    have the bundle's labels and styles. Parity and the fixture are taken against the plain PyTorch model."""
    from ..models import load_checkpoint
    if kind not in ("actor", "macvae"):
        raise ValueError(f"bundle.replace_model: kind must be 'actor' or 'macvae', got {kind!r}")
    path_m = os.path.join(out_dir, "manifest.json")
    if not os.path.isfile(path_m):
        raise FileNotFoundError(f"bundle.replace_model: no manifest.json in {out_dir} to replace a model of")
    before = check_manifest(out_dir)
    if before:
        raise RuntimeError(f"bundle.replace_model: the bundle in {out_dir} fails its check before the change: {before}")
    with open(path_m) as f:
        m = json.load(f)
    model, cfg = load_checkpoint(ckpt)
    if cfg.kind != kind:
        raise ValueError(f"bundle.replace_model: {ckpt} holds a {cfg.kind} model, expected {kind}")
    if list(cfg.labels) != m["labels"] or list(cfg.styles) != m["styles"]:
        raise ValueError(f"bundle.replace_model: {ckpt}'s labels/styles differ from the bundle's "
                         f"({len(cfg.labels)}/{len(cfg.styles)} vs {len(m['labels'])}/{len(m['styles'])})")
    i = next((k for k, e in enumerate(m["models"]) if e["kind"] == kind), None)
    if i is None:
        raise ValueError(f"bundle.replace_model: the bundle in {out_dir} has no {kind} model to replace")
    file_name = m["models"][i]["file"]
    path = os.path.join(out_dir, file_name)
    tmp = path + ".new"  # the bundle keeps its file until the new one passes parity
    try:
        _export_checked(model, kind, tmp, fast, shown=path)
    except Exception:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    os.replace(tmp, path)
    m["models"][i] = model_entry(path, cfg, file_name)
    rec = _training_record(ckpt)
    if kind == "macvae" and rec.get("pairs"):
        m["pairs_seen"] = pairs_seen(rec["pairs"], rec.get("pairs_synthetic") or {})
    if "train_examples" in rec:
        what = r"(MACVAE on )\d+( training windows)" if kind == "macvae" else r"(ACTOR on )\d+( single-action)"
        m["trained_on"] = re.sub(what, lambda g: f"{g.group(1)}{rec['train_examples']}{g.group(2)}", m["trained_on"])
    write_manifest(out_dir, m)
    if fixtures_dir:
        onnx_export.write_fixture(model, path, os.path.join(fixtures_dir, f"{kind}_step.json"))
    problems = check_manifest(out_dir)
    if problems:
        raise RuntimeError(f"bundle.replace_model: manifest check failed: {problems}")
    return m


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export bundle", description=__doc__.split("\n")[0])
    ap.add_argument("--dev", help="write an untrained dev bundle into this folder and stop")
    ap.add_argument("--macvae")
    ap.add_argument("--actor")
    ap.add_argument("--corpus", default="export/.cache/corpus")
    ap.add_argument("--body", default="public/models/body.bin")
    ap.add_argument("--out", default="public/models")
    ap.add_argument("--fixtures", default="tests/fixtures")
    ap.add_argument("--id", default="bandai-namco-default")
    ap.add_argument("--plain", action="store_true", help="export the plain decoder instead of the fast form")
    ap.add_argument("--window-kind", choices=["phase", "junction"], help="corpus windows that count for the stats")
    ap.add_argument("--replace", choices=["actor", "macvae"],
                    help="re-export only this model of the bundle in --out from its checkpoint (--actor or --macvae)")
    args = ap.parse_args(argv)
    if args.replace:
        ckpt = args.actor if args.replace == "actor" else args.macvae
        if not ckpt:
            ap.error(f"--replace {args.replace} needs --{args.replace} CKPT")
        m = replace_model(args.out, args.replace, ckpt, args.fixtures, fast=not args.plain)
        print(f"replaced {args.replace} in {os.path.join(args.out, 'manifest.json')}: {m['trained_on']}")
        return
    if args.dev:
        m = write_dev_bundle(args.dev, args.body)
        print(f"dev bundle in {args.dev}: {[e['file'] for e in m['models']]}")
        return
    if not (args.macvae and args.actor):
        ap.error("--macvae and --actor checkpoints are required (or --dev DIR)")
    stats = bundle_stats(args.corpus, args.window_kind)
    m = write_bundle(args.out, args.macvae, args.actor, stats, args.body, args.fixtures, args.id,
                     fast=not args.plain)
    print(f"wrote {os.path.join(args.out, 'manifest.json')} with {len(m['labels'])} labels, "
          f"{len(m['pairs_seen'])} pairs, models {[e['file'] for e in m['models']]}")
