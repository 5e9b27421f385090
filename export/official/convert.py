"""Convert the official MultiAct checkpoint into a model folder the page opens.

    python -m export official convert --ckpt last.pkl --release <MultiAct_RELEASE> --out <folder>
        [--smplh SMPLH_MALE.npz] [--body public/models/body.bin]
        [--infer-shapes --nhead N]   (reduced synthetic checkpoints only)
        [--form fast|plain]          (default fast: export/official/fast.py; plain: the whole window)

Writes <folder>/macvae.onnx, <folder>/manifest.json (docs/contracts.md) and, when the checkout
has one, <folder>/LICENSE-MultiAct.txt. Checks the ONNX graph against the replica's official-style
forward (batch 1 and 2, random lengths) and stops if they differ by more than --tol.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import torch

from export.official import babel, checkpoint, manifest, onnx_export, rotation
from export.official.fast import FastMacvaeWrapper
from export.official.reference import reference_motion
from export.official.replica import CVAE, NUM_JOINTS, OfficialConfig
from export.official.wrapper import MacvaeWrapper

ONNX_NAME = "macvae.onnx"
FORMS = {"fast": FastMacvaeWrapper, "plain": MacvaeWrapper}


def check_parity(cvae: CVAE, label_ids: list[int], onnx_path: Path, batch: int, seed: int) -> float:
    """max |onnxruntime(macvae.onnx) - reference_motion| on random inputs (lengths random)."""
    feeds = onnx_export.random_step_inputs(batch, cvae.cfg.max_input_len, cvae.cfg.embed_dim, len(label_ids), seed)
    prev = torch.from_numpy(feeds["prev"])
    b, w = prev.shape[:2]
    mats = rotation.rot6d_rows_to_matrix(prev[..., : NUM_JOINTS * 6].reshape(b, w, NUM_JOINTS, 6))
    aa = rotation.matrix_to_axis_angle(mats).reshape(b, w, -1)
    lengths = torch.from_numpy(np.stack([feeds["prev_len"], feeds["trans_len"], feeds["curr_len"]], 1))
    ref = reference_motion(cvae, label_ids, aa, prev[..., NUM_JOINTS * 6:], lengths, torch.from_numpy(feeds["action"]),
                           torch.from_numpy(feeds["z_p"]), torch.from_numpy(feeds["z_c"]))
    return float(np.abs(onnx_export.run_onnx(onnx_path, feeds) - ref).max())


def body_entry(path: Path | None, out: Path) -> dict | None:
    """Copy our body asset next to the model (optional); None = the user brings SMPL-H."""
    if path is None:
        return None
    if not path.is_file():
        raise SystemExit(f"convert: --body {path} is not a file")
    raw = path.read_bytes()
    if raw[:4] != b"MABD" or len(raw) < 12:
        raise SystemExit(f"convert: --body {path} is not a body.bin (no MABD magic)")
    length = int.from_bytes(raw[8:12], "little")
    try:
        header = json.loads(raw[12:12 + length].decode("utf-8"))
    except ValueError as e:
        raise SystemExit(f"convert: --body {path} has an unreadable header: {e}") from e
    target = out / path.name
    if path.resolve() != target.resolve():
        shutil.copyfile(path, target)
    sha, size = manifest.file_digest(target)
    return {"file": target.name, "sha256": sha, "bytes": size, "license": header.get("license", "unknown")}


def convert(ckpt: Path, release: Path, out: Path, smplh: Path | None = None, body: Path | None = None,
            infer_shapes: bool = False, nhead: int = 4, tol: float = 1e-4, log=print, form: str = "fast") -> dict:
    if form not in FORMS:
        raise ValueError(f"convert: form {form!r} is not one of {sorted(FORMS)}")
    t0 = time.time()
    rel = babel.read_release(release)
    cfg = None if infer_shapes else OfficialConfig(num_labels=len(rel.label_map))
    cvae, info = checkpoint.load_model(ckpt, cfg, nhead)
    cfg = info["config"]
    log(f"convert: loaded {info['tensors']} tensors from {ckpt} ({cfg}); "
        f"decoder.pos_enc.pe vs formula max |diff| = {info['pe_max_abs_diff']:.3g}")
    out.mkdir(parents=True, exist_ok=True)
    wrapper = FORMS[form](cvae, rel.used_ids)
    onnx_path = onnx_export.export(wrapper, out / ONNX_NAME)
    log(f"convert: wrote {onnx_path} ({form} form, {onnx_path.stat().st_size} bytes) in {time.time() - t0:.1f} s")
    parity = {f"batch{b}": check_parity(cvae, rel.used_ids, onnx_path, b, seed=b) for b in (1, 2, 3)}
    log(f"convert: onnxruntime vs replica max |diff|: {parity}")
    bad = {k: v for k, v in parity.items() if not v <= tol}
    if bad:
        raise SystemExit(f"convert: ONNX output differs from the replica by {bad} (> {tol})")
    lengths, fallback = babel.default_lengths(rel)
    if fallback:
        log(f"convert: stats.pkl lacks {fallback}; they get the mean lengths of the others")
    if smplh is not None:
        translation, source = manifest.smplh_translation(smplh), f"computed from {smplh.name}"
    else:
        translation, source = manifest.ESTIMATED_TRANSLATION, "estimate (no --smplh given)"
    doc = manifest.build(rel, cfg, onnx_path, lengths, fallback, translation, source,
                         {**parity, "tolerance": tol, "form": form}, body_entry(body, out))
    (out / "manifest.json").write_text(json.dumps(doc, indent=1))
    lic = Path(release) / "LICENSE"
    if lic.is_file():
        shutil.copyfile(lic, out / "LICENSE-MultiAct.txt")
    log(f"convert: wrote {out / 'manifest.json'} ({len(rel.used)} labels) in {time.time() - t0:.1f} s total")
    return doc


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export official convert",
                                 description="Convert the official MultiAct last.pkl to macvae.onnx + manifest.json")
    ap.add_argument("--ckpt", type=Path, required=True, help="last.pkl from the official README's download")
    ap.add_argument("--release", type=Path, required=True, help="root of a MultiAct_RELEASE checkout")
    ap.add_argument("--out", type=Path, required=True, help="model folder to write")
    ap.add_argument("--smplh", type=Path, help="SMPL-H npz (v_template, J_regressor) for the neutral pose height")
    ap.add_argument("--body", type=Path, help="our body.bin to reference (default: none, the user brings SMPL-H)")
    ap.add_argument("--infer-shapes", action="store_true", help="take widths/depths from the checkpoint (tests)")
    ap.add_argument("--nhead", type=int, default=4, help="attention heads with --infer-shapes (official: 4)")
    ap.add_argument("--tol", type=float, default=1e-4)
    ap.add_argument("--form", choices=sorted(FORMS), default="fast",
                    help="fast: decoder on the generated frames, two-vector cross-attention (default); plain: whole window")
    args = ap.parse_args(argv)
    try:
        convert(args.ckpt, args.release, args.out, args.smplh, args.body, args.infer_shapes, args.nhead, args.tol,
                form=args.form)
    except (checkpoint.CheckpointError, babel.ReleaseError, ValueError) as e:
        sys.exit(str(e))
