"""fp16-weight and int8 variants of a converted official model, judged by their deviation from fp32.

    python -m export official variants --model <folder>/macvae.onnx --out-dir <dir> [--json out.json]

- fp16w: float32 initializers of >= 1024 elements stored as float16, each behind one Cast to
  float32 (half the bytes; the arithmetic stays float32, as the WASM CPU kernels are float32).
- int8:  onnxruntime dynamic quantisation of the MatMul/Gemm weights (int8 per channel, activations
  quantised at run time); the fast form's small per-head cross-attention weights stay float32.

Deviation = max |variant - fp32| over every output frame (rotations and translation; frames after
trans_len + curr_len are zero in both) on the official fixture's step (fixture.step_inputs:
prev_len 8, trans_len 4, curr_len 12) and on random steps (onnx_export.random_step_inputs, batch 2).
There are no trained official weights here, so the evaluation harness cannot judge them; this is
the synthetic checkpoint's figure only.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np
import onnx
from onnx import numpy_helper

from export.official import fixture, onnx_export

VARIANTS = ("fp16w", "int8")
FP16_MIN_ELEMENTS = 1024


def fp16_weights(src: Path, dst: Path, min_elements: int = FP16_MIN_ELEMENTS) -> Path:
    """Float32 initializers of >= min_elements stored as float16, each behind one Cast node."""
    model = onnx.load(str(src))
    g = model.graph
    casts = []
    for init in g.initializer:
        if init.data_type != onnx.TensorProto.FLOAT or int(np.prod(init.dims)) < min_elements:
            continue
        half = init.name + "__fp16"
        arr = numpy_helper.to_array(init).astype(np.float16)
        casts.append(onnx.helper.make_node("Cast", [half], [init.name], to=onnx.TensorProto.FLOAT, name=half + "__cast"))
        init.CopyFrom(numpy_helper.from_array(arr, half))
    nodes = list(g.node)
    del g.node[:]
    g.node.extend(casts + nodes)
    onnx.save(model, str(dst))
    return Path(dst)


def batched_weight_matmuls(model: onnx.ModelProto) -> list[str]:
    """MatMul nodes whose weight (a constant input) has more than 2 dims: the fast form's per-head
    weights [H, d, dh]. onnxruntime's DynamicQuantizeMatMul takes per-channel zero points of 2-D
    weights only, so these stay float32."""
    ranks = {i.name: len(i.dims) for i in model.graph.initializer}
    return [n.name for n in model.graph.node if n.op_type == "MatMul" and any(ranks.get(x, 0) > 2 for x in n.input)]


def int8_dynamic(src: Path, dst: Path) -> Path:
    from onnxruntime.quantization import QuantType, quantize_dynamic

    exclude = batched_weight_matmuls(onnx.load(str(src), load_external_data=False))
    quantize_dynamic(str(src), str(dst), weight_type=QuantType.QInt8, per_channel=True,
                     op_types_to_quantize=["MatMul", "Gemm"], nodes_to_exclude=exclude)
    return Path(dst)


MAKERS = {"fp16w": fp16_weights, "int8": int8_dynamic}


def make(src: Path, out_dir: Path, variants=VARIANTS) -> dict[str, Path]:
    """{variant: out_dir/macvae.<variant>.onnx}."""
    out_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    for v in variants:
        if v not in MAKERS:
            raise ValueError(f"variants: unknown variant {v!r} (one of {VARIANTS})")
        out[v] = MAKERS[v](src, out_dir / f"{Path(src).stem}.{v}.onnx")
    return out


def _latent(path: Path) -> int:
    g = onnx.load(str(path), load_external_data=False).graph
    z = next(i for i in g.input if i.name == "z_p")
    return int(z.type.tensor_type.shape.dim[1].dim_value)


def judge_feeds(path: Path, num_labels: int, seeds=(0, 1, 2)) -> dict[str, dict[str, np.ndarray]]:
    """{"fixture": the fixture's step, "random<s>": random batch-2 steps} for a model file."""
    d = _latent(path)
    feeds = {"fixture": fixture.step_inputs(120, d)}
    feeds["fixture"]["action"] = feeds["fixture"]["action"] % num_labels
    for s in seeds:
        feeds[f"random{s}"] = onnx_export.random_step_inputs(2, 120, d, num_labels, seed=100 + s)
    return feeds


def deviation(reference: Path, variant: Path, num_labels: int) -> dict[str, float]:
    """max |variant - reference| per feed set, all frames, and the worst of them."""
    out = {}
    for name, feeds in judge_feeds(reference, num_labels).items():
        a, b = onnx_export.run_onnx(reference, feeds), onnx_export.run_onnx(variant, feeds)
        out[name] = float(np.abs(a - b).max())
        out[f"{name}_rot6d"] = float(np.abs(a[..., :312] - b[..., :312]).max())
        out[f"{name}_trans"] = float(np.abs(a[..., 312:] - b[..., 312:]).max())
    out["max"] = max(v for k, v in out.items() if "_" not in k)
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export official variants", description=__doc__.splitlines()[0])
    ap.add_argument("--model", type=Path, required=True, help="a converted macvae.onnx (its manifest.json beside it)")
    ap.add_argument("--out-dir", type=Path, required=True)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    ap.add_argument("--json", type=Path, help="write {variant: {file, bytes, deviation}} here")
    args = ap.parse_args(argv)
    doc = json.loads((args.model.parent / "manifest.json").read_text())
    num_labels = len(doc["labels"])
    report = {}
    for v, p in make(args.model, args.out_dir, args.variants.split(",")).items():
        dev = deviation(args.model, p, num_labels)
        report[v] = {"file": str(p), "bytes": os.path.getsize(p), "deviation_from_fp32": dev}
        print(f"{v:6s} {p}: {os.path.getsize(p)} bytes; max |diff| vs fp32: fixture {dev['fixture']:.3g} "
              f"(rot6d {dev['fixture_rot6d']:.3g}, trans {dev['fixture_trans']:.3g}), all {dev['max']:.3g}")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
