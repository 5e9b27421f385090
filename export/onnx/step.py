"""The step the app runs, as the bench times it: the manifest's first label, its default lengths and
the app's prev_len rule; inputs for MACVAE and ACTOR at a given batch (export/onnx/bench.py times them,
export/onnx/flops.py counts them; bench/page/step.mjs builds the same step in the page).
"""

from __future__ import annotations

import json
import os

import numpy as np

W = 120


def load_manifest(models_dir: str) -> dict:
    with open(os.path.join(models_dir, "manifest.json")) as f:
        return json.load(f)


def model_entry(manifest: dict, kind: str) -> dict:
    for m in manifest["models"]:
        if m["kind"] == kind:
            return m
    raise KeyError(f"export.onnx.step: the manifest has no {kind} model")


def step_lengths(manifest: dict) -> dict:
    """The app's step for the first label: {trans_len, curr_len, prev_len, actor_len}."""
    lab = manifest["labels"][0]
    d = manifest["default_lengths"][lab]
    t, c = int(d["transition"]), int(d["action"])
    w = int(manifest.get("window", W))
    return {"trans_len": t, "curr_len": c, "prev_len": max(4, min(c, w - t - c)), "actor_len": c}


def step_feeds(manifest: dict, kind: str, batch: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Contract inputs of one step (numpy), batch items identical but for the noise (as the app)."""
    e = model_entry(manifest, kind)
    d = int(e["latent"])
    w = int(manifest.get("window", W))
    lens = step_lengths(manifest)
    r = np.random.default_rng(seed)
    i64 = lambda v: np.full((batch,), v, np.int64)  # noqa: E731
    if kind == "actor":
        return {"action": i64(0), "style": i64(0), "length": i64(lens["actor_len"]),
                "z": r.standard_normal((batch, d)).astype(np.float32)}
    prev = np.zeros((batch, w, 315), np.float32)
    pose = np.asarray(manifest["neutral_pose"], np.float32)
    lp = lens["prev_len"]
    prev[:, :lp] = pose + 0.01 * r.standard_normal((batch, lp, 315)).astype(np.float32)
    return {"prev": prev, "prev_len": i64(lp), "trans_len": i64(lens["trans_len"]),
            "curr_len": i64(lens["curr_len"]), "action": i64(0), "style": i64(0),
            "z_p": r.standard_normal((batch, d)).astype(np.float32),
            "z_c": r.standard_normal((batch, d)).astype(np.float32)}
