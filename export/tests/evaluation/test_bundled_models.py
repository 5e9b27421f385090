"""The bundled ONNX models (public/models) generate a plausible spine over a recurrent rollout.

Joint positions (and so every metric of export.evaluation.evaluate) cannot see a pair of opposite twists about
the bones' own axes on spine1 and spine2, but the skinned waist pinches. An earlier bundle had
exactly that in every MACVAE frame (median local angle ~177 deg; real motion: 46 / 16 deg, never
over 90). This runs the shipped files through export.evaluation.rollout and checks the local angles.
"""

import json

import numpy as np
import pytest
import torch

from export import paths
from export.evaluation import rollout
from export.evaluation.joint_angles import angles
from export.evaluation.variants import OnnxModel, bundle_models

pytest.importorskip("onnxruntime")  # OnnxModel's sessions

MODELS = paths.MODELS
SPINE1, SPINE2 = 3, 6


def test_bundled_macvae_spine_is_not_twisted():
    manifest = json.loads((MODELS / "manifest.json").read_text())
    labels = manifest["labels"]
    models = bundle_models(MODELS)  # {kind: (onnx path, config from the manifest)}
    actor, macvae = (OnnxModel(*models[k]) for k in ("actor", "macvae"))
    lengths = manifest["default_lengths"]
    trans_len = np.array([lengths[l]["transition"] for l in labels])
    action_len = np.array([lengths[l]["action"] for l in labels])
    # Seen pairs first (gesture -> stand -> gesture), then two sequences of unseen pairs.
    seqs = [["bow", "stand", "wave-right-hand", "stand"], ["stand", "raise-up-both-hands", "stand", "bye"],
            ["walk", "kick", "run", "bow"], ["wave-left-hand", "wave-left-hand", "slash", "walk"]]
    ids = np.array([[labels.index(l) for l in s] for s in seqs])
    style = manifest["styles"].index("normal")
    motions = rollout.multiact(actor, macvae, ids, trans_len, action_len, torch.Generator().manual_seed(0), style=style)
    # MACVAE's frames: everything after each sequence's first (ACTOR) step.
    gen = np.concatenate([m.frames[m.steps[1].trans_start:] for m in motions])  # (N, 315)
    a = angles(gen)  # (N, 52) deg
    for j, name in ((SPINE1, "spine1"), (SPINE2, "spine2")):
        over = float((a[:, j] > 90).mean())
        med = float(np.median(a[:, j]))
        assert over < 0.05 and med < 90, (
            f"bundled macvae.onnx: {name} turned more than 90 deg in {100 * over:.0f}% of {len(gen)} generated "
            f"frames (median {med:.1f} deg; real motion ~46 / 16 deg for spine1 / spine2, never over 90): "
            f"a twisted waist (python -m export joint-angles)")
