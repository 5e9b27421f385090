"""ONNX export of MACVAE and ACTOR with the I/O of docs/contracts.md, plus parity fixtures.

    python -m export onnx --checkpoint runs/macvae/ckpt.pt --out public/models/macvae.onnx
    python -m export onnx --checkpoint runs/actor/ckpt.pt --out public/models/actor.onnx \
        --fixture tests/fixtures/actor_step.json

macvae: prev f32 [B,W,315], prev_len i64 [B], trans_len i64 [B], curr_len i64 [B], action i64 [B],
        style i64 [B], z_p f32 [B,D], z_c f32 [B,D] -> motion f32 [B,W,315]
actor:  action i64 [B], style i64 [B], length i64 [B], z f32 [B,D] -> motion f32 [B,W,315]
Batch is dynamic, W fixed. Encodings and masks are computed in the graph from the lengths; the
export fails if the file holds a constant of more than CONSTANT_LIMIT elements that is not a weight.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import warnings

import numpy as np
import onnx
import torch
import torch.nn as nn

from ..models import MACVAE, Actor, load_checkpoint

OPSET = 18
CONSTANT_LIMIT = 1024   # elements; anything larger that is not a parameter is an error
MAX_BYTES = 40 * 1024 * 1024

INPUTS = {
    "macvae": ["prev", "prev_len", "trans_len", "curr_len", "action", "style", "z_p", "z_c"],
    "actor": ["action", "style", "length", "z"],
}
OUTPUTS = ["motion"]


class _MacvaeGraph(nn.Module):
    def __init__(self, model: MACVAE):
        super().__init__()
        self.m = model

    def forward(self, prev, prev_len, trans_len, curr_len, action, style, z_p, z_c):
        return self.m.sample(prev, prev_len, trans_len, curr_len, action, style, z_p, z_c)


class _ActorGraph(nn.Module):
    def __init__(self, model: Actor):
        super().__init__()
        self.m = model

    def forward(self, action, style, length, z):
        return self.m.sample(action, style, length, z)


def kind_of(model) -> str:
    if isinstance(model, MACVAE):
        return "macvae"
    if isinstance(model, Actor):
        return "actor"
    raise TypeError(f"onnx_export: not a MACVAE or Actor model: {type(model).__name__}")


def example_inputs(model, batch: int, seed: int = 0) -> dict[str, torch.Tensor]:
    """Random valid inputs (lengths, ids, noise) for a model; used for export, tests and fixtures."""
    c = model.config
    g = torch.Generator().manual_seed(seed)
    w, d = c.window, c.latent
    n_styles = max(len(c.styles), 1)
    action = torch.randint(0, len(c.labels), (batch,), generator=g)
    style = torch.randint(0, n_styles, (batch,), generator=g)
    if kind_of(model) == "actor":
        length = torch.randint(1, w + 1, (batch,), generator=g)
        return {"action": action, "style": style, "length": length, "z": torch.randn(batch, d, generator=g)}
    prev_len = torch.randint(4, w // 2, (batch,), generator=g)
    trans_len = torch.randint(0, 11, (batch,), generator=g)
    curr_len = torch.stack([torch.randint(1, int(w - p - t) + 1, (1,), generator=g)[0]
                            for p, t in zip(prev_len, trans_len)])
    f = torch.arange(w)[None, :, None]
    prev = torch.randn(batch, w, 315, generator=g) * 0.5 * (f < prev_len[:, None, None])
    return {"prev": prev, "prev_len": prev_len, "trans_len": trans_len, "curr_len": curr_len,
            "action": action, "style": style, "z_p": torch.randn(batch, d, generator=g),
            "z_c": torch.randn(batch, d, generator=g)}


def run_torch(model, inputs: dict[str, torch.Tensor]) -> np.ndarray:
    kind = kind_of(model)
    with torch.no_grad():
        return model.sample(*[inputs[n] for n in INPUTS[kind]]).numpy()


def _constants(m: onnx.ModelProto):
    for init in m.graph.initializer:
        yield init.name, init
    for node in m.graph.node:
        if node.op_type == "Constant":
            for a in node.attribute:
                if a.type == onnx.AttributeProto.TENSOR:
                    yield node.output[0], a.t


def large_constants(path: str, params: dict[str, torch.Tensor], limit: int = CONSTANT_LIMIT) -> list[tuple[str, int]]:
    """(name, elements) of constants over `limit` elements that are not (a transpose/reshape of) a weight.

    The exporter may store a weight pre-transposed under a new name, so a constant counts as a weight
    when its sorted values equal the sorted values of some parameter of the same size."""
    from onnx import numpy_helper
    by_size: dict[int, list[np.ndarray]] = {}
    for t in params.values():
        by_size.setdefault(t.numel(), []).append(np.sort(t.detach().float().numpy().ravel()))
    found = []
    for name, tensor in _constants(onnx.load(path)):
        n = int(np.prod(tensor.dims)) if tensor.dims else 1
        if n <= limit:
            continue
        vals = np.sort(numpy_helper.to_array(tensor).astype(np.float32).ravel())
        if not any(np.array_equal(vals, p) for p in by_size.get(n, [])):
            found.append((name, n))
    return found


def export(model, path: str) -> str:
    """Export a MACVAE or Actor to ONNX (dynamic batch); verifies the constants and the file size."""
    kind = kind_of(model)
    model = model.eval()
    wrapper = (_MacvaeGraph if kind == "macvae" else _ActorGraph)(model).eval()
    ex = example_inputs(model, batch=2)
    names = INPUTS[kind]
    batch = torch.export.Dim("batch", min=1, max=4096)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    logging.getLogger("torch.onnx").setLevel(logging.ERROR)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(wrapper, tuple(ex[n] for n in names), path, input_names=names,
                          output_names=OUTPUTS, opset_version=OPSET, dynamo=True, external_data=False,
                          dynamic_shapes={n: {0: batch} for n in names}, verbose=False)
    big = large_constants(path, dict(model.named_parameters()))
    if big:
        raise RuntimeError(f"onnx_export: {path} holds large non-weight constants {big}")
    got = [i.name for i in onnx.load(path).graph.input]
    if got != names:
        raise RuntimeError(f"onnx_export: {path} inputs are {got}, expected {names}")
    size = os.path.getsize(path)
    if size > MAX_BYTES:
        raise RuntimeError(f"onnx_export: {path} is {size} bytes, over the {MAX_BYTES} limit")
    return path


def run_onnx(path: str, inputs: dict[str, torch.Tensor]) -> np.ndarray:
    import onnxruntime as ort
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    sess = ort.InferenceSession(path, sess_options=opts, providers=["CPUExecutionProvider"])
    feeds = {i.name: inputs[i.name].numpy() for i in sess.get_inputs()}
    return sess.run(None, feeds)[0]


def parity(model, path: str, batches=(1, 3), seed: int = 0) -> float:
    """Max |PyTorch - onnxruntime| over random inputs of the given batch sizes."""
    worst = 0.0
    for i, b in enumerate(batches):
        ex = example_inputs(model, b, seed=seed + i)
        worst = max(worst, float(np.abs(run_torch(model, ex) - run_onnx(path, ex)).max()))
    return worst


def write_fixture(model, onnx_path: str, out: str, batch: int = 2, seed: int = 7) -> dict:
    """Inputs and expected outputs (PyTorch, checked against onnxruntime to 1e-4) as JSON."""
    kind = kind_of(model)
    ex = example_inputs(model, batch, seed)
    ref = run_torch(model, ex)
    got = run_onnx(onnx_path, ex)
    err = float(np.abs(ref - got).max())
    if err > 1e-4:
        raise RuntimeError(f"onnx_export.write_fixture: onnxruntime differs from PyTorch by {err}")
    fixture = {
        "kind": kind, "model": os.path.basename(onnx_path), "batch": batch, "window": model.config.window,
        "latent": model.config.latent, "tolerance": 1e-4, "onnxruntime_max_abs_diff": err,
        "inputs": {n: ex[n].tolist() for n in INPUTS[kind]},
        "input_dtypes": {n: ("float32" if ex[n].is_floating_point() else "int64") for n in INPUTS[kind]},
        "outputs": {"motion": ref.astype(np.float64).tolist()},
    }
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with open(out, "w") as f:
        json.dump(fixture, f)
    return fixture


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export onnx", description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--out", required=True, help="the .onnx file to write")
    ap.add_argument("--fixture", help="also write a parity fixture JSON here")
    args = ap.parse_args(argv)
    model, _ = load_checkpoint(args.checkpoint)
    export(model, args.out)
    err = parity(model, args.out)
    print(f"{args.out}: {os.path.getsize(args.out)} bytes, PyTorch vs onnxruntime max abs diff "
          f"{err:.2e} (batch 1 and 3)")
    if err > 1e-4:
        raise SystemExit(f"onnx_export: parity {err} above 1e-4")
    if args.fixture:
        write_fixture(model, args.out, args.fixture)
        print(f"wrote {args.fixture}")
