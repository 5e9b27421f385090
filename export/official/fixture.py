"""Writes the TypeScript parity fixture for a converted official model.

    python -m export official fixture        (writes tests/fixtures/official/{macvae.onnx,manifest.json}
                                             and tests/fixtures/official_step.json)

The model is a tiny synthetic checkpoint in the official layout (random weights, reduced width and
depth) converted by convert.py, so the folder is exactly what the page opens for the real model.
official_step.json holds one step: the inputs (prev given by its first prev_len frames; the rest of
the 120-frame window is zero) and the expected motion frames [0, trans_len + curr_len) computed by
the replica's official-style forward (frames after that are zero).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import torch

from export.official import checkpoint, convert, onnx_export, rotation, synthetic
from export.official.reference import reference_motion
from export.official.replica import NUM_JOINTS

REPO = Path(__file__).resolve().parents[2]
TINY = dict(embed_dim=16, nhead=2, enc_layers=1, dec_layers=1, dim_feedforward=32, num_labels=64)
STEP = dict(prev_len=8, trans_len=4, curr_len=12, action=7, seed=11)


def step_inputs(window: int, latent: int) -> dict[str, np.ndarray]:
    g = torch.Generator().manual_seed(STEP["seed"])
    aa = 0.6 * torch.randn(1, window, NUM_JOINTS, 3, generator=g)
    six = rotation.matrix_to_rot6d_rows(rotation.axis_angle_to_matrix(aa)).reshape(1, window, -1)
    prev = torch.cat((six, 0.3 * torch.randn(1, window, 3, generator=g)), dim=2)
    prev[:, STEP["prev_len"]:] = 0
    one = lambda k: np.array([STEP[k]], np.int64)  # noqa: E731
    return {"prev": prev.numpy().astype(np.float32), "prev_len": one("prev_len"), "trans_len": one("trans_len"),
            "curr_len": one("curr_len"), "action": one("action"), "style": np.zeros(1, np.int64),
            "z_p": torch.randn(1, latent, generator=g).numpy(), "z_c": torch.randn(1, latent, generator=g).numpy()}


def write(out_dir: Path = REPO / "tests" / "fixtures") -> dict:
    model_dir = out_dir / "official"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        synthetic.write_release(tmp / "release", TINY["num_labels"], seed=3)
        torch.save(synthetic.random_state_dict(seed=3, **TINY), tmp / "last.pkl")
        convert.convert(tmp / "last.pkl", tmp / "release", model_dir, infer_shapes=True, nhead=TINY["nhead"])
        cvae, _ = checkpoint.load_model(tmp / "last.pkl", None, TINY["nhead"])
        label_ids = json.loads((model_dir / "manifest.json").read_text())["models"][0]["config"]["label_ids"]
    feeds = step_inputs(cvae.cfg.max_input_len, cvae.cfg.embed_dim)
    prev = torch.from_numpy(feeds["prev"])
    mats = rotation.rot6d_rows_to_matrix(prev[..., : NUM_JOINTS * 6].reshape(1, -1, NUM_JOINTS, 6))
    aa = rotation.matrix_to_axis_angle(mats).reshape(1, prev.shape[1], -1)
    lengths = torch.tensor([[STEP["prev_len"], STEP["trans_len"], STEP["curr_len"]]])
    ref = reference_motion(cvae, label_ids, aa, prev[..., NUM_JOINTS * 6:], lengths, torch.from_numpy(feeds["action"]),
                           torch.from_numpy(feeds["z_p"]), torch.from_numpy(feeds["z_c"]))[0]
    ort_out = onnx_export.run_onnx(model_dir / convert.ONNX_NAME, feeds)[0]
    n = STEP["trans_len"] + STEP["curr_len"]
    doc = {
        "description": "One macvae step of a tiny synthetic model in the official MultiAct layout "
                       "(tests/fixtures/official/macvae.onnx). prev: frames [0, prev_len) given, the rest "
                       "of the [1, window, 315] tensor is zero. expected: motion frames [0, trans_len + "
                       "curr_len) from the PyTorch replica; the rest of the output is zero.",
        "model": "official/macvae.onnx", "manifest": "official/manifest.json",
        "window": int(cvae.cfg.max_input_len), "latent": int(cvae.cfg.embed_dim), "tolerance": 1e-4,
        "inputs": {"prev_frames": feeds["prev"][0, : STEP["prev_len"]].astype(np.float64).tolist(),
                   **{k: int(feeds[k][0]) for k in ("prev_len", "trans_len", "curr_len", "action", "style")},
                   "z_p": feeds["z_p"][0].astype(np.float64).tolist(), "z_c": feeds["z_c"][0].astype(np.float64).tolist()},
        "expected": {"motion_frames": ref[:n].tolist()},
        "onnxruntime_python_max_abs_diff": float(np.abs(ort_out - ref).max()),
    }
    (out_dir / "official_step.json").write_text(json.dumps(doc))
    return doc


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export official fixture", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "tests" / "fixtures",
                    help="writes <out>/official/{macvae.onnx,manifest.json} and <out>/official_step.json")
    d = write(ap.parse_args(argv).out)
    print(f"fixture: official_step.json written; onnxruntime vs replica max |diff| = "
          f"{d['onnxruntime_python_max_abs_diff']:.3g}")
