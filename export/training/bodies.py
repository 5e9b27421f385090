"""Which body the vertex losses use.

- A Bandai-Namco corpus: our body (public/models/body.bin), whose T-pose its joint rotations are
  relative to.
- A BABEL corpus (AMASS motion, rotations relative to the SMPL-H rest): the user's SMPL-H model npz
  (--smplh), read by export/body/smplh.py with the page's rules (src/core/smplh.ts), never written
  anywhere. Without one, the "vertices" are the 22 body joints of FK on our body's skeleton: the
  vertex terms become joint-position terms, and the log says so.
"""

from __future__ import annotations

import numpy as np

from ..body.asset import load_body
from . import losses

JOINTS = 22  # body joints through the wrists (BodyVertices' default)


def joint_positions(rest_joints, parents) -> losses.BodyVertices:
    """A BodyVertices whose points are the first JOINTS joints themselves (each skinned to its joint)."""
    rest = np.asarray(rest_joints, dtype=np.float32)
    idx = np.zeros((JOINTS, 4), dtype=np.int64)
    idx[:, 0] = np.arange(JOINTS)
    w = np.zeros((JOINTS, 4), dtype=np.float32)
    w[:, 0] = 1.0
    return losses.BodyVertices(rest, parents, rest[:JOINTS], idx, w, count=JOINTS, joints=JOINTS)


def training_body(corpus_source: str, body_path: str, vertices: int, smplh: str | None = None
                  ) -> tuple[losses.BodyVertices, dict]:
    """(the loss body, a record for the log). corpus_source: build_info's "source" ("babel" or other)."""
    if smplh:
        from ..body.smplh import read_smplh
        body = read_smplh(smplh)
        return losses.BodyVertices.from_body(body, vertices), {
            "loss_body": "smplh", "smplh": str(smplh), "vertices": vertices,
            "note": "vertex losses on the user's SMPL-H model (not stored in the run)"}
    if corpus_source == "babel":
        body = load_body(body_path)
        return joint_positions(body.rest_joints, body.parents), {
            "loss_body": "joints", "vertices": 0, "skeleton": str(body_path),
            "note": (f"no SMPL-H body file (--smplh): the vertex terms are JOINT-POSITION terms on the "
                     f"{JOINTS} body joints of {body_path}'s skeleton")}
    return losses.BodyVertices.from_body(load_body(body_path), vertices), {
        "loss_body": "body.bin", "body": str(body_path), "vertices": vertices}
