"""Export of the MacvaeWrapper to ONNX (opset 18, dynamic batch, W = 120) and its parity check."""

from __future__ import annotations

import io
import logging
import warnings
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import torch

from export.official.replica import NUM_JOINTS
from export.official.wrapper import INPUT_NAMES, OUTPUT_NAMES, MacvaeWrapper, example_inputs

OPSET = 18


def export(wrapper: MacvaeWrapper, path: Path, opset: int = OPSET) -> Path:
    """Write wrapper as ONNX at path (single file); inputs/outputs named as docs/contracts.md."""
    wrapper.eval()
    batch = torch.export.Dim("batch", min=1, max=1024)
    shapes = {name: {0: batch} for name in INPUT_NAMES}
    logging.getLogger("torch.onnx").setLevel(logging.ERROR)
    with warnings.catch_warnings(), redirect_stdout(io.StringIO()), torch.no_grad():
        warnings.simplefilter("ignore")
        program = torch.onnx.export(
            wrapper, example_inputs(2, wrapper.window, wrapper.d), dynamo=True, opset_version=opset,
            input_names=INPUT_NAMES, output_names=OUTPUT_NAMES, dynamic_shapes=shapes, verbose=False,
        )
        program.save(str(path))
    return Path(path)


def random_step_inputs(batch: int, window: int, latent: int, num_labels: int, seed: int) -> dict[str, np.ndarray]:
    """Random well-formed inputs: rotations within 3 rad, random lengths that fit the window."""
    g = torch.Generator().manual_seed(seed)
    aa = torch.randn(batch, window, NUM_JOINTS, 3, generator=g)
    aa = aa / aa.norm(dim=-1, keepdim=True) * (torch.rand(batch, window, NUM_JOINTS, 1, generator=g) * 3.0)
    from export.official import rotation  # local: keeps this module light to import

    six = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(aa)).reshape(batch, window, -1)
    prev = torch.cat((six, torch.randn(batch, window, 3, generator=g)), dim=2)
    prev_len = torch.randint(4, 60, (batch,), generator=g)
    trans_len = torch.randint(0, 12, (batch,), generator=g)
    room = window - prev_len - trans_len
    curr_len = 1 + (torch.rand(batch, generator=g) * (room - 1).float()).long()
    valid = torch.arange(window).unsqueeze(0) < prev_len.unsqueeze(1)
    prev = prev * valid.unsqueeze(-1)  # frames after prev_len are zero, as the page sends them
    return {
        "prev": prev.numpy().astype(np.float32), "prev_len": prev_len.numpy(), "trans_len": trans_len.numpy(),
        "curr_len": curr_len.numpy(), "action": torch.randint(0, num_labels, (batch,), generator=g).numpy(),
        "style": np.zeros(batch, np.int64),
        "z_p": torch.randn(batch, latent, generator=g).numpy(), "z_c": torch.randn(batch, latent, generator=g).numpy(),
    }


def run_onnx(path: Path, feeds: dict[str, np.ndarray]) -> np.ndarray:
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    return sess.run(None, feeds)[0]


def parity(wrapper: MacvaeWrapper, path: Path, batch: int, seed: int) -> float:
    """max |onnxruntime - PyTorch wrapper| on random inputs of the given batch size."""
    feeds = random_step_inputs(batch, wrapper.window, wrapper.d, wrapper.num_labels, seed)
    with torch.no_grad():
        ref = wrapper(*(torch.from_numpy(feeds[n]) for n in INPUT_NAMES)).numpy()
    return float(np.abs(run_onnx(path, feeds) - ref).max())
