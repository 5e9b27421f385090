"""PyTorch eager vs onnxruntime (Python) for one model step, and the graph variants the web bench times.

    python -m export bench [--models public/models] [--reps 20] [--quick]

The step is what the app runs: MACVAE with the first label's default transition/action lengths and
prev_len = min(its action length, W - t - c) (the app's rule), batch 1 and 4; ACTOR with that action
length. Inputs come from the manifest (lengths, latent size, neutral pose), shapes from the model files.

PyTorch needs weights: the checkpoint named by --macvae-ckpt / --actor-ckpt (default
runs/<kind>/ckpt.pt when its config equals the manifest's), else the manifest's architecture with
random weights (the timing does not depend on the values; the JSON says which was used).
Variants written to export/.cache/bench/<bundle id>/ (read by `npm run bench` too):
  <kind>.plain.onnx (onnx_export of the model as is), <kind>.fast.onnx (export/onnx/fast_attention.py),
  <kind>.fast.<v>.onnx for v in export/onnx/optimize.py; "bundle" rows time the bundle's own file.
Prints a table; writes the rows under "python" in reports/bench.json (other keys are kept).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import time

import numpy as np
import torch

from ..models import build_model, config_from_dict, read_checkpoint
from . import fast_attention, flops, onnx_export, optimize
from .step import W, load_manifest, model_entry, step_feeds, step_lengths

CACHE = os.path.join("export", ".cache", "bench")
REPORT = os.path.join("reports", "bench.json")


def torch_model(manifest: dict, kind: str, ckpt: str | None):
    """(model, weights) where weights says 'checkpoint <path>' or 'random'."""
    config = config_from_dict(dict(model_entry(manifest, kind)["config"]))
    model = build_model(config).eval()
    path = ckpt or os.path.join("runs", kind, "ckpt.pt")
    if os.path.isfile(path):
        state = read_checkpoint(path)
        if config_from_dict(state["config"]).to_dict() == config.to_dict():
            model.load_state_dict(state["model"])
            return model.eval(), f"checkpoint {path}"
        if ckpt:
            raise SystemExit(f"export.onnx.bench: {ckpt} has another config than the manifest's {kind} model")
    torch.manual_seed(0)
    return model, "random (manifest architecture)"


def timed_interleaved(fns: list, warmup: int, reps: int) -> list[dict]:
    """Warm up each fn, then `reps` rounds running every fn once (load changes hit all alike)."""
    for fn in fns:
        for _ in range(warmup):
            fn()
    ts = [[] for _ in fns]
    for _ in range(reps):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            ts[i].append((time.perf_counter() - t0) * 1e3)
    return [{"median_ms": statistics.median(t), "min_ms": min(t), "max_ms": max(t), "reps": reps} for t in ts]


def ort_session(path: str, threads: int):
    import onnxruntime as ort
    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])


def build_variants(models_dir: str, manifest: dict, kind: str, model, out_dir: str) -> dict[str, str]:
    """{variant: path}: bundle = the bundle's own file (whatever form it was exported in); plain and
    fast = this model exported in the plain / fast form; fast.<v> = optimize.py variants of fast."""
    os.makedirs(out_dir, exist_ok=True)
    out = {"bundle": os.path.join(models_dir, model_entry(manifest, kind)["file"])}
    for name, m in (("plain", model), ("fast", fast_attention.fast_model(model).eval())):
        path = os.path.join(out_dir, f"{kind}.{name}.onnx")
        with open(os.devnull, "w") as null, contextlib.redirect_stdout(null), contextlib.redirect_stderr(null):
            onnx_export.export(m, path)  # (the exporter is chatty)
        out[name] = path
    made = optimize.make_variants(out["fast"], out_dir, optimize.VARIANTS)
    for v, p in made.items():
        out[f"fast.{v}"] = p
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export bench", description=__doc__.split("\n")[0])
    ap.add_argument("--models", default="public/models")
    ap.add_argument("--macvae-ckpt")
    ap.add_argument("--actor-ckpt")
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--report", default=REPORT)
    args = ap.parse_args(argv)
    manifest = load_manifest(args.models)
    out_dir = os.path.join(CACHE, manifest["id"])
    threads = [int(t) for t in args.threads.split(",")]
    rows, info = [], {"bundle": manifest["id"], "models_dir": args.models, "step": step_lengths(manifest),
                      "variants": {}, "weights": {}, "parity_vs_plain_torch": {}, "flops": {}, "bytes": {}}
    for kind, ckpt in (("macvae", args.macvae_ckpt), ("actor", args.actor_ckpt)):
        model, weights = torch_model(manifest, kind, ckpt)
        fast = fast_attention.fast_model(model).eval()
        info["weights"][kind] = weights
        variants = build_variants(args.models, manifest, kind, model, out_dir)
        info["variants"][kind] = variants
        for v, p in variants.items():
            info["bytes"][f"{kind}.{v}"] = os.path.getsize(p)
        for b in (1, 4):
            feeds = step_feeds(manifest, kind, b)
            tfeeds = {k: torch.from_numpy(v) for k, v in feeds.items()}
            names = onnx_export.INPUTS[kind]
            ref = onnx_export.run_torch(model, tfeeds)
            for v, p in variants.items():
                if v == "bundle" and not weights.startswith("checkpoint"):
                    continue  # the bundle file has other weights than the random model
                got = optimize.run(p, feeds)
                info["parity_vs_plain_torch"][f"{kind}.{v}.b{b}"] = float(np.abs(ref - got).max())
            for v, p in variants.items():
                info["flops"].setdefault(f"{kind}.{v}.b{b}", flops.count(p, feeds)["total"])
            for th in threads:
                torch.set_num_threads(th)
                jobs = []  # (row, fn)
                for name, m in (("plain", model), ("fast", fast)):
                    def run_torch(m=m):
                        with torch.no_grad():
                            m.sample(*[tfeeds[n] for n in names])
                    jobs.append(({"runtime": "pytorch-eager", "variant": name}, run_torch))
                for v, p in variants.items():
                    s = ort_session(p, th)
                    jobs.append(({"runtime": "onnxruntime-python", "variant": v}, lambda s=s: s.run(None, feeds)))
                stats = timed_interleaved([fn for _, fn in jobs], args.warmup, args.reps)
                for (row, _), st in zip(jobs, stats):
                    rows.append({**row, "model": kind, "batch": b, "threads": th, **st})
    torch.set_num_threads(1)
    info["sgemm_peak"] = {"1024": flops.sgemm_peak(1024), "model_ff": flops.sgemm_peak(
        m=W, k=int(model_entry(manifest, "macvae")["config"]["d_model"]),
        n=int(model_entry(manifest, "macvae")["config"]["ff"]))}
    info["torch"] = torch.__version__
    import onnxruntime
    info["onnxruntime"] = onnxruntime.__version__
    info["rows"] = rows
    print(f"{'runtime':20s} {'model':7s} {'variant':16s} {'B':>2s} {'thr':>3s} {'median':>8s} {'min':>8s} {'max':>8s}  GFLOP/s")
    for r in rows:
        fl = info["flops"].get(f"{r['model']}.{r['variant'] if r['runtime'] != 'pytorch-eager' else r['variant']}.b{r['batch']}")
        g = f"{fl / r['median_ms'] / 1e6:.1f}" if fl else ""
        print(f"{r['runtime']:20s} {r['model']:7s} {r['variant']:16s} {r['batch']:2d} {r['threads']:3d} "
              f"{r['median_ms']:8.2f} {r['min_ms']:8.2f} {r['max_ms']:8.2f}  {g}")
    sp = info["sgemm_peak"]
    print(f"sgemm peak 1 thread: 1024^3 best {sp['1024']['best_gflops']:.1f} GFLOP/s (median "
          f"{sp['1024']['median_gflops']:.1f}); at {sp['model_ff']['shape']} best {sp['model_ff']['best_gflops']:.1f}")
    report = {}
    if os.path.isfile(args.report):
        with open(args.report) as f:
            report = json.load(f)
    report["python"] = info
    os.makedirs(os.path.dirname(os.path.abspath(args.report)), exist_ok=True)
    with open(args.report, "w") as f:
        json.dump(report, f, indent=1)
    print(f"wrote {args.report} (python)")
