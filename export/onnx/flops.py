"""FLOPs of one model step counted from the ONNX graph, and the measured native sgemm peak.

    python -m export flops --model public/models/macvae.onnx [--batch 1] [--peak] [--json]

Counting: the graph is run once (onnxruntime, optimisations off, every intermediate tensor made a
graph output) on the bench's step inputs, so every shape is the real one, data-dependent lengths
included (the fast graph's decoder length). FLOPs = 2 x multiply-adds of MatMul, Gemm, Conv
(and FusedMatMul where an optimised graph has it); attention is MatMuls in these graphs and counted
separately (a MatMul with no initializer operand). Element-wise work is not counted.

Peak: sgemm GFLOP/s of torch.matmul on one thread, at 1024^3 and at the model's own largest
matrix shape (the ceiling an ideal runtime could reach on this machine, per core).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import onnx

from .step import load_manifest, step_feeds

MAC_OPS = ("MatMul", "Gemm", "Conv", "FusedMatMul", "MatMulInteger", "ConvInteger")


def _all_outputs_model(path: str) -> tuple[onnx.ModelProto, list[str]]:
    model = onnx.load(path)
    inferred = onnx.shape_inference.infer_shapes(model)
    types = {v.name: v.type.tensor_type.elem_type for v in
             list(inferred.graph.value_info) + list(inferred.graph.output) + list(inferred.graph.input)}
    have = {o.name for o in model.graph.output}
    names = []
    for node in model.graph.node:
        for o in node.output:
            if o and o not in have and o in types and types[o]:
                model.graph.output.append(onnx.helper.make_tensor_value_info(o, types[o], None))
                names.append(o)
                have.add(o)
    return model, names


def shapes_of_run(path: str, feeds: dict[str, np.ndarray]) -> dict[str, tuple[int, ...]]:
    """Shape of every tensor (inputs, initializers, intermediates) on one run of the graph."""
    import onnxruntime as ort
    model, _ = _all_outputs_model(path)
    so = ort.SessionOptions()
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    so.intra_op_num_threads = 1
    sess = ort.InferenceSession(model.SerializeToString(), so, providers=["CPUExecutionProvider"])
    outs = sess.run(None, feeds)
    shapes = {o.name: tuple(v.shape) for o, v in zip(sess.get_outputs(), outs)}
    shapes.update({k: tuple(v.shape) for k, v in feeds.items()})
    for init in model.graph.initializer:
        shapes[init.name] = tuple(init.dims)
    for node in model.graph.node:
        if node.op_type == "Constant":
            for a in node.attribute:
                if a.type == onnx.AttributeProto.TENSOR:
                    shapes[node.output[0]] = tuple(a.t.dims)
    return shapes


def _matmul_flops(a: tuple, b: tuple, out: tuple) -> int:
    if len(a) == 1:
        a = (1,) + a
    if len(b) == 1:
        b = b + (1,)
    k = a[-1]
    return 2 * int(np.prod(out)) * int(k)


def count(path: str, feeds: dict[str, np.ndarray]) -> dict:
    """{total, matmul_weights, attention, conv, nodes} FLOPs of one run on feeds."""
    model = onnx.load(path)
    shapes = shapes_of_run(path, feeds)
    inits = {i.name for i in model.graph.initializer}
    consts = {n.output[0] for n in model.graph.node if n.op_type == "Constant"}
    res = {"total": 0, "matmul_weights": 0, "attention": 0, "conv": 0, "nodes": 0}
    for node in model.graph.node:
        if node.op_type not in MAC_OPS:
            continue
        ins = [shapes.get(i) for i in node.input]
        out = shapes.get(node.output[0])
        if out is None or any(s is None for s in ins[:2]):
            continue
        if node.op_type in ("Conv", "ConvInteger"):
            w = ins[1]  # (Cout, Cin/g, k...)
            fl = 2 * int(np.prod(out)) * int(np.prod(w[1:]))
            res["conv"] += fl
        elif node.op_type == "Gemm":
            attrs = {a.name: a.i for a in node.attribute if a.type == onnx.AttributeProto.INT}
            k = ins[0][0] if attrs.get("transA", 0) else ins[0][1]
            fl = 2 * int(np.prod(out)) * int(k)
            res["matmul_weights"] += fl
        else:
            attrs = {a.name: a.i for a in node.attribute if a.type == onnx.AttributeProto.INT}
            a = ins[0]
            k = a[-2] if attrs.get("transA", 0) else a[-1]
            fl = 2 * int(np.prod(out)) * int(k)
            weighted = any(i in inits or i in consts for i in node.input[:2])
            res["matmul_weights" if weighted else "attention"] += fl
        res["total"] += fl
        res["nodes"] += 1
    return res


def sgemm_peak(n: int = 1024, m: int | None = None, k: int | None = None, reps: int = 10,
               threads: int = 1) -> dict:
    """GFLOP/s of torch.matmul (m x k) @ (k x n) on `threads` threads: best and median of reps."""
    import torch
    m = m or n
    k = k or n
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        a, b = torch.randn(m, k), torch.randn(k, n)
        inner = max(1, int(2e8 // (2 * m * n * k)))
        for _ in range(2):
            torch.matmul(a, b)
        rates = []
        for _ in range(reps):
            t0 = time.perf_counter()
            for _ in range(inner):
                torch.matmul(a, b)
            dt = (time.perf_counter() - t0) / inner
            rates.append(2 * m * n * k / dt / 1e9)
    finally:
        torch.set_num_threads(old)
    return {"shape": [m, k, n], "threads": threads, "best_gflops": max(rates),
            "median_gflops": float(np.median(rates)), "reps": reps}


def step_counts(models_dir: str, files: dict[str, str], batches=(1, 4)) -> dict[str, int]:
    """{"<kind>.<variant>.b<batch>": FLOPs} of the bench step (export/onnx/step.py) for each file."""
    manifest = load_manifest(models_dir)
    out = {}
    for key, path in files.items():
        kind = key.split(".")[0]
        for b in batches:
            out[f"{key}.b{b}"] = count(path, step_feeds(manifest, kind, b))["total"]
    return out


def main(argv=None) -> None:
    from .optimize import random_feeds
    ap = argparse.ArgumentParser(prog="python -m export flops", description=__doc__.split("\n")[0])
    ap.add_argument("--model", action="append", default=[], help="a model file (random valid inputs)")
    ap.add_argument("--batch", type=int, default=1)
    ap.add_argument("--step", help="a bundle folder: count the bench step instead; files as KEY=PATH")
    ap.add_argument("--file", action="append", default=[], help="with --step: <kind>.<variant>=path")
    ap.add_argument("--peak", action="store_true", help="also measure the native sgemm peak")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    out = {"models": {p: count(p, random_feeds(p, args.batch)) for p in args.model}}
    if args.step:
        out["step"] = step_counts(args.step, dict(f.split("=", 1) for f in args.file))
    if args.peak:
        out["sgemm_1024"] = sgemm_peak(1024)
    if args.json:
        print(json.dumps(out))
        return
    for p, c in out["models"].items():
        print(f"{p}: {c['total'] / 1e6:.1f} MFLOP (weights {c['matmul_weights'] / 1e6:.1f}, attention "
              f"{c['attention'] / 1e6:.1f}, conv {c['conv'] / 1e6:.1f}) in {c['nodes']} nodes")
    for k, v in out.get("step", {}).items():
        print(f"{k}: {v / 1e6:.1f} MFLOP")
    if args.peak:
        s = out["sgemm_1024"]
        print(f"sgemm 1024^3, 1 thread: best {s['best_gflops']:.1f} GFLOP/s, median {s['median_gflops']:.1f}")
