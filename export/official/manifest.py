"""manifest.json for a converted official model folder (format of docs/contracts.md, kind macvae).

Also the neutral pose: a canonical standing frame with identity joint rotations, global orientation
Rx(+90 deg) (SMPL-H body Y up -> world Z up, facing world -Y) and a translation that puts an SMPL-H
body's soles at z = 0 (exact from a user's SMPL-H npz, else an estimate).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from export.official.babel import Release
from export.official.replica import NUM_JOINTS, OUT_FRAME, OfficialConfig
from export.official.wrapper import INPUT_NAMES

# Without an SMPL-H file: pelvis 0.9 m above the floor, no horizontal offset. An ESTIMATE (adult
# SMPL-H templates stand with the pelvis roughly 0.9 m above the soles); --smplh gives the exact value.
ESTIMATED_TRANSLATION = (0.0, 0.0, 0.9)
IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
RX90_6D = (1.0, 0.0, 0.0, 0.0, 0.0, -1.0)  # rows of [[1,0,0],[0,0,-1],[0,1,0]]

LICENSE = ("MIT (MultiAct_RELEASE code and checkpoint, Copyright (c) 2023 Taeryung Lee; the notice is "
           "copied into this folder as LICENSE-MultiAct.txt when the checkout has one). The model was "
           "trained on BABEL labels of AMASS motion with the SMPL-H body: the BABEL, AMASS and SMPL-H (MPI) "
           "licences apply to it and to any SMPL-H body used to show it; none of those files is shipped.")
ATTRIBUTION = ("MultiAct: Long-Term 3D Human Motion Generation from Multiple Actions (T. Lee, G. Moon, "
               "K. M. Lee, AAAI 2023), https://github.com/TaeryungLee/MultiAct_RELEASE; converted to ONNX "
               "by MultiAct Web (export/official).")
INPUT_ROTATION = ("prev is our 6D (first two rows, docs/contracts.md); the graph converts it to axis-angle "
                  "(52x3 + 3 translation = 159 per frame), the official network's input, and converts the "
                  "official 6D output (two Gram-Schmidt columns) back to our 6D rows.")


def smplh_translation(npz_path: Path) -> tuple[float, float, float]:
    """Translation x with the rest pelvis at world (0, 0, h) and the lowest vertex at z = 0, for
    global orientation Rx(+90): vertex world = R0 (v - J0) + J0 + x (AMASS/SMPL-H convention)."""
    try:
        data = np.load(npz_path, allow_pickle=False)
        v = np.asarray(data["v_template"], np.float64)  # [6890, 3]
        jreg = np.asarray(data["J_regressor"], np.float64)  # [52, 6890]
    except Exception as e:  # noqa: BLE001
        raise ValueError(f"manifest: cannot read v_template / J_regressor from {npz_path}: {e}") from e
    if v.ndim != 2 or v.shape[1] != 3 or jreg.ndim != 2 or jreg.shape[1] != v.shape[0]:
        raise ValueError(f"manifest: {npz_path} has v_template {v.shape}, J_regressor {jreg.shape}")
    j0 = jreg[0] @ v  # rest pelvis joint, body frame
    # world z of a vertex = (v_y - J0_y) + J0_z + x_z; world xy of the pelvis = J0_xy + x_xy
    return float(-j0[0]), float(-j0[1]), float(j0[1] - v[:, 1].min() - j0[2])


def neutral_pose(translation: tuple[float, float, float]) -> list[float]:
    """[315]: Rx(+90) global orientation, identity joints, the given translation."""
    frame = list(RX90_6D) + list(IDENTITY_6D) * (NUM_JOINTS - 1) + list(translation)
    assert len(frame) == OUT_FRAME
    return frame


def file_digest(path: Path) -> tuple[str, int]:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest(), Path(path).stat().st_size


def io_spec(window: int, latent: int) -> tuple[list[dict], list[dict]]:
    shapes = {"prev": ["B", window, OUT_FRAME], "z_p": ["B", latent], "z_c": ["B", latent]}
    inputs = [{"name": n, "dtype": "float32" if n in shapes else "int64", "shape": shapes.get(n, ["B"])}
              for n in INPUT_NAMES]
    return inputs, [{"name": "motion", "dtype": "float32", "shape": ["B", window, OUT_FRAME]}]


def build(rel: Release, cfg: OfficialConfig, onnx_path: Path, default_lengths: dict, fallback: list[str],
          translation: tuple[float, float, float], translation_source: str, parity: dict,
          body: dict | None, model_id: str = "multiact-official") -> dict:
    sha, size = file_digest(onnx_path)
    inputs, outputs = io_spec(cfg.max_input_len, cfg.embed_dim)
    config = {
        "official": cfg.to_dict(),
        "label_ids": rel.used_ids,  # official BABEL ids of `labels`, same order (embedding rows)
        "input_rotation": INPUT_ROTATION,
        "style": "accepted and ignored (the official model has no style)",
        "lengths": {
            "prev_min": cfg.s1_end_len, "transition_max": 118, "action_min": 1,
            "total_max": cfg.max_input_len,
            "official_recipe": ("main/generator.py: curr_len = default action + 2 and prev_len = previous "
                                "curr_len - 2 (the last 2 generated frames are dropped before they are "
                                "appended or used as the next prev); if prev_len + trans_len + curr_len "
                                "> 115, curr_len = 115 - trans_len - (prev_len + 2)"),
            "default_lengths_from": "recursive/stats.pkl: int(mean(tr_len)), int(mean(S2_len))",
            "default_lengths_fallback_labels": fallback,
        },
        "neutral_pose_translation": translation_source,
        "parity": parity,
    }
    return {
        "format": "multiact-manifest", "version": 1, "id": model_id, "fps": 20, "window": cfg.max_input_len,
        "labels": list(rel.used), "styles": [], "default_lengths": default_lengths,
        "pairs_seen": [],  # BABEL pair counts are not part of the release; not known here
        "neutral_pose": neutral_pose(translation),
        "trained_on": "BABEL action labels of AMASS motion (SMPL-H), official MultiAct checkpoint last.pkl",
        "license": LICENSE, "attribution": ATTRIBUTION,
        "body": body,
        "models": [{
            "kind": "macvae", "file": onnx_path.name, "sha256": sha, "bytes": size, "latent": cfg.embed_dim,
            "input_rotation": INPUT_ROTATION, "config": config, "inputs": inputs, "outputs": outputs,
        }],
    }
