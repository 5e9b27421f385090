"""Native step time of converted official models: onnxruntime (Python, CPU), interleaved runs.

    python -m export official bench --file fast=<dir>/macvae.onnx [--file plain=...] \
        [--steps 17/9/17,60/10/50] [--threads 1] [--reps 20] [--warmup 3] [--json out.json]

One recurrent step at batch 1 for each prev/trans/curr step: every round runs every file once, so a
change in machine load hits all alike. Rows: {runtime "onnxruntime-python", model "official",
variant, step, batch, threads, median_ms, min_ms, max_ms, reps, cpu_median_ms, cpu_min_ms}.
cpu_*: the calling thread's CPU time per run (time.thread_time; with 1 intra-op thread onnxruntime
computes on the caller's thread). On a loaded machine the wall figures grow with preemption, the CPU
ones barely do, so they are the figures to compare across runs taken under different load.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
import onnx

from export.official import onnx_export

DEFAULT_STEPS = "17/9/17,60/10/50"


def parse_step(text: str) -> tuple[int, int, int]:
    try:
        lp, lt, lc = (int(v) for v in text.split("/"))
    except ValueError as e:
        raise ValueError(f"official bench: step {text!r} is not prev/trans/curr, e.g. 17/9/17") from e
    if lp < 4 or lt < 0 or lc < 1 or lp + lt + lc > 120:
        raise ValueError(f"official bench: step {text!r} does not fit the 120-frame window (prev >= 4, curr >= 1)")
    return lp, lt, lc


def step_feeds(latent: int, step: tuple[int, int, int], batch: int = 1, seed: int = 0) -> dict[str, np.ndarray]:
    """random_step_inputs with the given lengths (prev zero after prev_len, as the page sends it)."""
    feeds = onnx_export.random_step_inputs(batch, 120, latent, 1, seed)
    lp, lt, lc = step
    feeds["prev"][:, lp:] = 0.0
    for name, v in (("prev_len", lp), ("trans_len", lt), ("curr_len", lc)):
        feeds[name] = np.full(batch, v, np.int64)
    return feeds


def session(path: Path, threads: int):
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    so.inter_op_num_threads = 1
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(str(path), so, providers=["CPUExecutionProvider"])


def bench(files: dict[str, Path], steps: list[str], threads: int = 1, reps: int = 20, warmup: int = 3) -> list[dict]:
    jobs = []  # (row, session, feeds)
    for variant, path in files.items():
        g = onnx.load(str(path), load_external_data=False).graph
        latent = int(next(i for i in g.input if i.name == "z_p").type.tensor_type.shape.dim[1].dim_value)
        t0 = time.perf_counter()
        s = session(path, threads)
        create_ms = (time.perf_counter() - t0) * 1e3
        for st in steps:
            row = {"runtime": "onnxruntime-python", "model": "official", "variant": variant, "step": st,
                   "batch": 1, "threads": threads, "create_ms": create_ms}
            jobs.append((row, s, step_feeds(latent, parse_step(st))))
    for _, s, f in jobs:
        for _ in range(warmup):
            s.run(None, f)
    times = [[] for _ in jobs]
    cpu = [[] for _ in jobs]
    for _ in range(reps):
        for i, (_, s, f) in enumerate(jobs):
            t0, c0 = time.perf_counter(), time.thread_time()
            s.run(None, f)
            times[i].append((time.perf_counter() - t0) * 1e3)
            cpu[i].append((time.thread_time() - c0) * 1e3)
    return [{**row, "median_ms": statistics.median(t), "min_ms": min(t), "max_ms": max(t), "reps": reps,
             "cpu_median_ms": statistics.median(c), "cpu_min_ms": min(c)}
            for (row, _, _), t, c in zip(jobs, times, cpu)]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export official bench", description=__doc__.splitlines()[0])
    ap.add_argument("--file", action="append", required=True, help="variant=path/to/macvae.onnx (repeatable)")
    ap.add_argument("--steps", default=DEFAULT_STEPS)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--json", type=Path, help="write the rows here")
    args = ap.parse_args(argv)
    files = {}
    for item in args.file:
        name, sep, path = item.partition("=")
        if not sep or not Path(path).is_file():
            raise SystemExit(f"official bench: --file {item!r} is not variant=<existing file>")
        files[name] = Path(path)
    rows = bench(files, args.steps.split(","), args.threads, args.reps, args.warmup)
    for r in rows:
        print(f"{r['variant']:8s} {r['step']:9s} t{r['threads']} median {r['median_ms']:8.2f} ms "
              f"(min {r['min_ms']:.2f}, max {r['max_ms']:.2f}, {r['reps']} reps; thread CPU median "
              f"{r['cpu_median_ms']:.2f} ms)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
