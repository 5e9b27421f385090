"""fp16 / int8 variants of a bundle's ONNX files, kept only where the evaluation harness says so (issue #7).

    python -m export variants [--bundle public/models] [--corpus DIR] [--runs runs] [--reps 5]
        [--quick] [--out reports] [--cache export/.cache/variants]

For macvae.onnx and actor.onnx of the bundle, export/onnx/optimize.py makes the fp16 (`fp16w`: float16
weights behind a Cast) and int8 (`int8`: dynamic MatMul/Gemm quantisation) variants into the cache
folder; then fp32 (the bundle file itself), fp16 and int8 run through onnxruntime (CPU, 1 thread) on
the same inputs and the same standard-normal noise, and their generated S_c get the action metrics of
export/evaluation/evaluate.py's action section (same recognizer, same features, same capped sampling):
- macvae: the real test windows' S_p, prepared by rollout.macvae_step exactly as for the PyTorch model
  (last frames that fit, face-front/zero canonicalization per the model config, left-aligned, zero
  padding, prev_len / trans_len / curr_len / action / style ids of the window), via
  generate_windows; the ONNX file sits behind the models' `generate` interface (OnnxModel).
- actor: the test windows' action labels, S_c lengths and styles (evaluate's `actor` row).
Per repetition r (noise seed seed + r, capped window sample drawn once per repetition and shared by
all variants): FID vs real test S_c features, FID vs real train S_c features, top-1; then
metrics.mean_interval over the repetitions -> [mean, low, high] (95% Student-t).

Decision rule: a variant is kept iff its MEAN fid_test lies in fp32's fid_test interval [low, high]
AND its MEAN top1 lies in fp32's top1 interval (both closed, 1e-12 slack for float equality).
Also recorded: file bytes and max |variant - fp32| of the raw ONNX outputs (B, 120, 315) over all
evaluation inputs. Writes reports/variants.json ({model: {variant: {fid_test, fid_train, top1,
bytes, max_abs_dev, kept}}, "meta": {...}}) and reports/variants.md.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..models import config_from_dict
from ..onnx import optimize
from ..onnx.onnx_export import INPUTS
from ..paths import CACHE, sha256_file
from . import metrics
from .eval_data import EvalData, load_eval_data
from .recognize import Recognize
from .recognizer import load_recognizer, recognizer_path
from .rollout import actor_step, macvae_step, style_ids
from .settings import capped

MODELS = ("macvae", "actor")
VARIANTS = {"fp16": "fp16w", "int8": "int8"}  # our name -> export/onnx/optimize.py variant
METRICS = ("fid_test", "fid_train", "top1")
RULE = ("kept iff mean fid_test lies in fp32's 95% fid_test interval [low, high] and mean top1 lies in "
        "fp32's 95% top1 interval (closed intervals, Student-t over repetitions)")
DEFAULT_CACHE = CACHE / "variants"


@dataclass
class Settings:
    reps: int = 5
    cap_per_label: int = 40  # windows per label in each generated / reference sample (settings.capped)
    seed: int = 0
    threads: int = 1
    quick: bool = False


QUICK = Settings(reps=2, cap_per_label=6, quick=True)


class OnnxModel:
    """A contract ONNX file behind the `generate` interface of export/models (config from the manifest),
    so rollout.macvae_step / actor_step feed it exactly what they feed the PyTorch model. The raw
    outputs of every call are kept in `outputs` (for the deviation from fp32)."""

    def __init__(self, path: str | Path, config, threads: int = 1):
        import onnxruntime as ort
        so = ort.SessionOptions()
        so.intra_op_num_threads = threads
        so.inter_op_num_threads = 1
        self.path, self.config, self.outputs = str(path), config, []
        self.sess = ort.InferenceSession(self.path, so, providers=["CPUExecutionProvider"])
        self.names = INPUTS[config.kind]
        have = [i.name for i in self.sess.get_inputs()]
        if sorted(have) != sorted(self.names):
            raise ValueError(f"variants: {path} inputs {have} are not the {config.kind} contract {self.names}")

    def generate(self, *args) -> torch.Tensor:
        feeds = {}
        for n, a in zip(self.names, args, strict=True):
            a = a.detach().cpu().numpy() if torch.is_tensor(a) else np.asarray(a)
            feeds[n] = a.astype(np.int64 if a.dtype.kind in "iu" else np.float32)
        out = self.sess.run(None, feeds)[0]
        self.outputs.append(out)
        return torch.from_numpy(out)


def generate_windows(name: str, model, actor, w, idx: np.ndarray, gen: torch.Generator,
                     batch: int = 256) -> list[tuple]:
    """'macvae': (S_p, T, S_c) continuing the windows' real S_p; 'actor': (None, None, S_c) single steps."""
    out = []
    for s in range(0, len(idx), batch):
        ii = idx[s:s + batch]
        if name == "macvae":
            prev = [w.part(i, "prev") for i in ii]
            t, c = macvae_step(model, prev, w.action[ii], w.trans_len[ii], w.curr_len[ii], style_ids(model, w.style[ii]), gen)
            out += list(zip(prev, t, c))
        elif name == "actor":
            out += [(None, None, c) for c in actor_step(actor, w.action[ii], w.curr_len[ii], style_ids(actor, w.style[ii]), gen)]
        else:
            raise ValueError(f"variants.generate_windows: unknown method {name!r}")
    return out


def bundle_models(bundle: str | Path) -> dict[str, tuple[Path, object]]:
    """{kind: (onnx path, config)} of the manifest's macvae / actor entries."""
    bundle = Path(bundle)
    m = json.loads((bundle / "manifest.json").read_text())
    return {e["kind"]: (bundle / e["file"], config_from_dict(e["config"])) for e in m["models"] if e["kind"] in MODELS}


def make_variant_files(src: str | Path, cache: str | Path) -> dict[str, str]:
    """{"fp32": src, "fp16": ..., "int8": ...}; variants in cache/<stem>-<sha12>/ (made once per source file)."""
    src = str(src)
    out_dir = Path(cache) / f"{Path(src).stem}-{sha256_file(src)[:12]}"
    stem = Path(src).stem
    want = {v: out_dir / f"{stem}.{opt}.onnx" for v, opt in VARIANTS.items()}
    missing = [VARIANTS[v] for v, p in want.items() if not p.is_file()]
    if missing:
        optimize.make_variants(src, str(out_dir), missing)
    return {"fp32": src, **{v: str(p) for v, p in want.items()}}


def real_features(rec: Recognize, data: EvalData) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Recognizer (logits, features) of the real train / test windows' S_c (evaluate's references)."""
    return {s: rec([data.windows[s].part(i, "curr") for i in range(len(data.windows[s]))]) for s in ("train", "test")}


def decide(ref: dict, row: dict, eps: float = 1e-12) -> bool:
    """The decision rule (RULE): row's means inside ref's (fp32's) intervals for fid_test and top1."""
    return all(ref[k][1] - eps <= row[k][0] <= ref[k][2] + eps for k in ("fid_test", "top1"))


def evaluate_files(kind: str, files: dict[str, str], config, data: EvalData, rec: Recognize, real: dict,
                   settings: Settings, log=print) -> dict[str, dict]:
    """Metrics of each file (files["fp32"] is the reference) on the same inputs and noise per repetition."""
    if "fp32" not in files:
        raise ValueError("variants.evaluate_files: files must include the fp32 reference")
    if list(config.labels) != list(data.labels):
        raise ValueError(f"variants: {kind} labels {list(config.labels)} differ from the corpus labels "
                         f"{list(data.labels)}")
    test_w, train_w = data.windows["test"], data.windows["train"]
    if getattr(config, "use_style", False) and len(test_w) and int(test_w.style.max()) >= len(config.styles):
        raise ValueError(f"variants: corpus style id {int(test_w.style.max())} outside the {kind} "
                         f"model's {len(config.styles)} styles")
    names = ["fp32"] + [n for n in files if n != "fp32"]
    models = {n: OnnxModel(files[n], config, settings.threads) for n in names}
    per = {n: {k: [] for k in METRICS} for n in names}
    dev = {n: 0.0 for n in names}
    for r in range(settings.reps):
        t0 = time.time()
        rng = np.random.default_rng([settings.seed, r])
        gen_idx = capped(test_w.action, settings.cap_per_label, rng)
        ref_tr = capped(train_w.action, settings.cap_per_label, rng)
        ref_te = capped(test_w.action, settings.cap_per_label, rng)
        f_tr, f_te = real["train"][1][ref_tr], real["test"][1][ref_te]
        ref_out = None
        for n in names:
            m = models[n]
            m.outputs = []
            gen = torch.Generator().manual_seed(settings.seed + r)  # same noise for every variant
            if kind == "macvae":
                out = generate_windows("macvae", m, None, test_w, gen_idx, gen)
            else:
                out = generate_windows("actor", None, m, test_w, gen_idx, gen)
            lg, ft, _ = rec.with_foot([c for _, _, c in out])
            per[n]["fid_test"].append(metrics.fid(ft, f_te))
            per[n]["fid_train"].append(metrics.fid(ft, f_tr))
            per[n]["top1"].append(metrics.topk_accuracy(lg, test_w.action[gen_idx], 1))
            raw = np.concatenate(m.outputs)
            if ref_out is None:
                ref_out = raw
            dev[n] = max(dev[n], float(np.abs(raw - ref_out).max()))
        log(f"variants: {kind} repetition {r + 1}/{settings.reps} ({len(gen_idx)} windows, "
            f"{len(names)} files) in {time.time() - t0:.0f}s")
    res = {}
    for n in names:
        row = {k: metrics.mean_interval(v) for k, v in per[n].items()}
        row.update(bytes=os.path.getsize(files[n]), max_abs_dev=dev[n], file=files[n])
        res[n] = row
    for n in names:
        res[n]["kept"] = decide(res["fp32"], res[n])
    return res


def run_bundle(bundle: str | Path, data: EvalData, recognizer, settings: Settings, cache: str | Path = DEFAULT_CACHE,
               log=print, extra: dict | None = None) -> dict:
    """Everything but loading: variants of each bundle model, evaluated. extra: {kind: {name: path}}
    more files to judge against fp32 (tests: a corrupted copy)."""
    t0 = time.time()
    torch.manual_seed(settings.seed)
    rec = Recognize(recognizer, data)
    real = real_features(rec, data)
    log(f"variants: real features of {len(data.windows['train'])} train / {len(data.windows['test'])} "
        f"test windows in {time.time() - t0:.0f}s")
    out: dict = {}
    for kind, (path, cfg) in bundle_models(bundle).items():
        files = {**make_variant_files(path, cache), **(extra or {}).get(kind, {})}
        out[kind] = evaluate_files(kind, files, cfg, data, rec, real, settings, log)
    out["meta"] = {"rule": RULE, "settings": asdict(settings), "bundle": str(bundle), "source": data.source,
                   "windows": {s: len(w) for s, w in data.windows.items()}, "seconds": time.time() - t0}
    return out


def _fmt(t: list[float], digits: int) -> str:
    return f"{t[0]:.{digits}f} [{t[1]:.{digits}f}, {t[2]:.{digits}f}]"


def write_reports(res: dict, out: str | Path, command: str) -> tuple[Path, Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    jp, mp = out / "variants.json", out / "variants.md"
    jp.write_text(json.dumps(res, indent=1) + "\n")
    meta = res["meta"]
    lines = ["# ONNX fp16 / int8 variants against fp32 (issue #7)", "",
             f"    {command}", "",
             f"Bundle `{meta['bundle']}`, corpus {meta['source']}; {meta['settings']['reps']} repetitions, "
             f"at most {meta['settings']['cap_per_label']} test windows per label, onnxruntime CPU "
             f"{meta['settings']['threads']} thread; {meta['seconds']:.0f} s.", "",
             f"Rule: {meta['rule']}. Triples are mean [low, high]; max |dev| is over the raw ONNX outputs.", ""]
    for kind in MODELS:
        if kind not in res:
            continue
        lines += [f"## {kind}", "", "| variant | bytes | fid_test | fid_train | top1 | max abs dev | kept |",
                  "|---|---:|---|---|---|---:|---|"]
        for n, row in res[kind].items():
            lines.append(f"| {n} | {row['bytes']} | {_fmt(row['fid_test'], 2)} | {_fmt(row['fid_train'], 2)} | "
                         f"{_fmt(row['top1'], 3)} | {row['max_abs_dev']:.2e} | {'yes' if row['kept'] else 'no'} |")
        flat = [k for k in ("fid_test", "top1") if res[kind]["fp32"][k][1] == res[kind]["fp32"][k][2]]
        if flat:
            lines.append(f"fp32's {' and '.join(flat)} interval has zero width (the same value every "
                         "repetition): a variant is kept on that metric only if it matches it exactly.\n")
        lines.append("")
    mp.write_text("\n".join(lines))
    return jp, mp


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export variants", description=__doc__.split("\n")[0])
    ap.add_argument("--bundle", default="public/models")
    ap.add_argument("--corpus", default=None)
    ap.add_argument("--runs", default="runs", help="the recognizer is runs/recognizer/recognizer.pt (as evaluate)")
    ap.add_argument("--recognizer", default=None, help="default: <runs>/recognizer/recognizer.pt")
    ap.add_argument("--reps", type=int, default=None)
    ap.add_argument("--quick", action="store_true", help="2 repetitions, at most 6 windows per label")
    ap.add_argument("--out", default="reports")
    ap.add_argument("--cache", default=str(DEFAULT_CACHE))
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    settings = Settings(**asdict(QUICK)) if args.quick else Settings()
    if args.reps:
        settings.reps = args.reps
    settings.threads = args.threads
    recognizer, _ = load_recognizer(recognizer_path(args.recognizer, args.runs))
    data = load_eval_data(args.corpus)
    res = run_bundle(args.bundle, data, recognizer, settings, args.cache)
    cmd = "python -m export variants " + " ".join(argv if argv is not None else __import__("sys").argv[1:])
    jp, mp = write_reports(res, args.out, cmd.strip())
    for kind in MODELS:
        for n, row in res.get(kind, {}).items():
            print(f"{kind:6s} {n:5s} {row['bytes']:9d} B  fid_test {_fmt(row['fid_test'], 2)}  "
                  f"top1 {_fmt(row['top1'], 3)}  dev {row['max_abs_dev']:.2e}  {'KEPT' if row['kept'] else 'dropped'}")
    print(f"variants: wrote {jp} and {mp} in {res['meta']['seconds']:.0f}s")
