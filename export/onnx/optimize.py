"""ONNX graph variants of a bundle model: offline-optimised (fused), fp16 weights, int8 dynamic.

    python -m export optimize --model public/models/macvae.onnx --out-dir export/.cache/variants \
        [--variants ort,onnxscript,fp16w,int8]

- ort:        onnxruntime's offline optimiser at the "extended" level (constant folding, Gelu /
              LayerNorm / MatMul+Add / attention-mask fusions into com.microsoft ops that every
              onnxruntime build, WASM included, carries). Not the "all" level: its layout
              transforms are specific to the CPU that ran them.
- onnxscript: the onnxscript optimiser + default rewrite rules (constant folding, dead code,
              redundant Cast/Reshape/Transpose removal), standard ONNX ops only.
- fp16w:      float32 weights stored as float16 (half the bytes) behind a Cast to float32, so the
              arithmetic stays float32 (the WASM CPU kernels are float32); rounding error ~1e-3 rel.
- int8:       onnxruntime dynamic quantisation of MatMul/Gemm weights (per-channel int8, activations
              quantised at run time: MatMulInteger / DynamicQuantizeLinear).

Every variant keeps the graph's inputs and outputs; `parity(a, b)` measures how far two files' outputs
are apart on the same random inputs (the ort/onnxscript variants must stay within 1e-4).
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import onnx
from onnx import numpy_helper

VARIANTS = ("ort", "onnxscript", "fp16w", "int8")


def ort_optimize(src: str, dst: str) -> str:
    import onnxruntime as ort
    so = ort.SessionOptions()
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_EXTENDED
    so.optimized_model_filepath = dst
    ort.InferenceSession(src, so, providers=["CPUExecutionProvider"])
    return dst


def onnxscript_optimize(src: str, dst: str) -> str:
    import onnxscript.optimizer
    import onnxscript.rewriter
    model = onnx.load(src)
    model = onnxscript.optimizer.optimize(model)
    model = onnxscript.rewriter.rewrite(model)
    model = onnxscript.optimizer.optimize(model)
    onnx.save(model, dst)
    return dst


def fp16_weights(src: str, dst: str, min_elements: int = 1024) -> str:
    """Float32 initializers of >= min_elements stored as float16, each behind one Cast node."""
    model = onnx.load(src)
    g = model.graph
    casts = []
    for init in g.initializer:
        if init.data_type != onnx.TensorProto.FLOAT or int(np.prod(init.dims)) < min_elements:
            continue
        arr = numpy_helper.to_array(init).astype(np.float16)
        name = init.name
        half = name + "__fp16"
        init.CopyFrom(numpy_helper.from_array(arr, half))
        casts.append(onnx.helper.make_node("Cast", [half], [name], to=onnx.TensorProto.FLOAT,
                                           name=f"{half}__cast"))
    nodes = list(g.node)
    del g.node[:]
    g.node.extend(casts + nodes)
    onnx.checker.check_model(model)
    onnx.save(model, dst)
    return dst


def int8_dynamic(src: str, dst: str) -> str:
    from onnxruntime.quantization import QuantType, quantize_dynamic
    from onnxruntime.quantization.shape_inference import quant_pre_process
    pre = dst + ".pre.onnx"
    try:
        quant_pre_process(src, pre, skip_symbolic_shape=True)
    except Exception:  # noqa: BLE001 - pre-processing is an optional clean-up
        pre = src
    quantize_dynamic(pre, dst, weight_type=QuantType.QInt8, per_channel=True,
                     op_types_to_quantize=["MatMul", "Gemm"])
    if pre != src and os.path.exists(pre):
        os.remove(pre)
    return dst


MAKERS = {"ort": ort_optimize, "onnxscript": onnxscript_optimize, "fp16w": fp16_weights, "int8": int8_dynamic}


def make_variants(src: str, out_dir: str, variants=VARIANTS) -> dict[str, str]:
    """{variant: path} written as out_dir/<stem>.<variant>.onnx."""
    os.makedirs(out_dir, exist_ok=True)
    stem = os.path.splitext(os.path.basename(src))[0]
    out = {}
    for v in variants:
        if v not in MAKERS:
            raise ValueError(f"optimize: unknown variant {v!r} (one of {VARIANTS})")
        out[v] = MAKERS[v](src, os.path.join(out_dir, f"{stem}.{v}.onnx"))
    return out


def random_feeds(path: str, batch: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Valid random inputs for a contract model (macvae or actor), read from its graph inputs."""
    g = onnx.load(path, load_external_data=False).graph
    names = [i.name for i in g.input]
    dims = {i.name: [d.dim_value for d in i.type.tensor_type.shape.dim] for i in g.input}
    r = np.random.default_rng(seed)
    w = 120
    i64 = lambda v: np.asarray(v, np.int64)  # noqa: E731
    if "prev" in names:
        w = dims["prev"][1]
        lp = r.integers(4, w // 2, batch)
        lt = r.integers(0, 11, batch)
        lc = np.array([r.integers(1, w - p - t + 1) for p, t in zip(lp, lt)])
        prev = (r.standard_normal((batch, w, 315)) * 0.5 * (np.arange(w)[None, :, None] < lp[:, None, None]))
        d = dims["z_p"][1]
        return {"prev": prev.astype(np.float32), "prev_len": i64(lp), "trans_len": i64(lt), "curr_len": i64(lc),
                "action": i64(np.zeros(batch)), "style": i64(np.zeros(batch)),
                "z_p": r.standard_normal((batch, d)).astype(np.float32),
                "z_c": r.standard_normal((batch, d)).astype(np.float32)}
    d = dims["z"][1]
    return {"action": i64(np.zeros(batch)), "style": i64(np.zeros(batch)),
            "length": i64(r.integers(1, w + 1, batch)), "z": r.standard_normal((batch, d)).astype(np.float32)}


def run(path: str, feeds: dict[str, np.ndarray], threads: int = 1) -> np.ndarray:
    import onnxruntime as ort
    so = ort.SessionOptions()
    so.intra_op_num_threads = threads
    sess = ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])
    return sess.run(None, feeds)[0]


def parity(a: str, b: str, batches=(1, 3), seeds=(0, 1)) -> float:
    """Max |a - b| of two model files' outputs over random valid inputs."""
    worst = 0.0
    for s in seeds:
        for bs in batches:
            feeds = random_feeds(a, bs, seed=s)
            worst = max(worst, float(np.abs(run(a, feeds) - run(b, feeds)).max()))
    return worst


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export optimize", description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--out-dir", required=True)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args(argv)
    for v, p in make_variants(args.model, args.out_dir, args.variants.split(",")).items():
        print(f"{v:10s} {p}: {os.path.getsize(p)} bytes, max |diff| vs source {parity(args.model, p):.2e}")
