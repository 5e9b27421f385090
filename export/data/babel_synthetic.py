"""Synthetic files in the BABEL + AMASS layouts, for tests and for trying the BABEL path without the data.

    python -m export babel-synthetic --out /tmp/babel_synth [--sequences 8] [--seed 0]

Writes <out>/babel/{train,val}.json (BABEL release rows: feat_p, dur, seq_ann, frame_ann with
proc_label, act_cat, start_t, end_t), <out>/amass/<feat_p> (SMPL-H npz: poses (T, 156), trans,
mocap_framerate, betas, gender) and <out>/babel_label.py (`label` = {name: id} with 'transition': 4,
`label_over_twenty`). The motion is random smooth joint oscillations, NOT human motion; nothing in it
comes from BABEL or AMASS. Each frame-level row alternates actions, with a BABEL "transition" segment
between some of them.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

LABELS = {"walk": 11, "stand": 12, "transition": 4, "wave": 13, "kick": 14, "sit": 15, "jump": 16}
OVER_TWENTY = ["walk", "stand", "wave", "kick", "sit"]   # "jump" is in the map but not in label_over_twenty
FRAME_RATES = (60.0, 100.0, 120.0)


def label_file_text(labels: dict[str, int] = LABELS, over_twenty: list[str] = OVER_TWENTY) -> str:
    return ("# synthetic babel_label.py (test data, not the official file)\n"
            f"label = {json.dumps(labels)}\n\nlabel_over_twenty = {json.dumps(over_twenty)}\n")


def amass_npz(path: Path, seconds: float, fps: float, rng: np.random.Generator) -> None:
    """A smooth random SMPL-H motion: body joints oscillate, the root walks forward, upright (Z up)."""
    t = np.arange(int(round(seconds * fps))) / fps
    poses = np.zeros((len(t), 156))
    freq, phase, amp = rng.uniform(0.3, 1.2, 51), rng.uniform(0, 6.28, 51), rng.uniform(0.05, 0.4, 51)
    for j in range(51):
        poses[:, 3 + 3 * j] = amp[j] * np.sin(2 * np.pi * freq[j] * t + phase[j])
    poses[:, 0] = np.pi / 2  # global orientation Rx(90): the Y-up body stands in the Z-up world
    trans = np.stack([0.3 * np.sin(0.2 * t), 0.8 * t, 0.9 + 0.02 * np.sin(3 * t)], 1)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, poses=poses, trans=trans, mocap_framerate=np.array(fps), betas=rng.normal(size=16) * 0.3,
             gender=np.array("neutral"))


def frame_labels(seconds: float, rng: np.random.Generator, names: list[str]) -> list[dict]:
    """Action segments of 1.5-3 s that tile [0, seconds), a 0.5 s transition between every other pair."""
    out, t, i = [], 0.0, 0
    while t < seconds - 0.5:
        name = names[i % len(names)] if i % 3 != 2 else names[(i + 1) % len(names)]
        end = min(seconds, t + float(rng.uniform(1.5, 3.0)))
        out.append({"proc_label": name, "raw_label": name, "act_cat": [name], "seg_id": f"s{i}",
                    "start_t": round(t, 3), "end_t": round(end, 3)})
        t = end
        if i % 2 == 1 and t < seconds - 1.0:
            out.append({"proc_label": "transition", "raw_label": "transition", "act_cat": ["transition"],
                        "seg_id": f"t{i}", "start_t": round(t, 3), "end_t": round(t + 0.5, 3)})
            t += 0.5
        i += 1
    return out


def write(out: Path, sequences: int = 8, seed: int = 0, seconds: tuple[float, float] = (8.0, 14.0)) -> dict:
    """Write the synthetic release; returns {split: [sid, ...]} and the paths."""
    rng = np.random.default_rng(seed)
    names = [n for n in LABELS if n != "transition" and n != "jump"]
    (out / "babel").mkdir(parents=True, exist_ok=True)
    (out / "babel_label.py").write_text(label_file_text())
    sids: dict[str, list[str]] = {}
    for split, count in (("train", sequences), ("val", max(2, sequences // 4))):
        rows = {}
        for k in range(count):
            sid = f"{split}{k}"
            dur = float(rng.uniform(*seconds))
            fps = FRAME_RATES[k % len(FRAME_RATES)]
            feat_p = f"SYNTH/{split}/{sid}_poses.npz"
            amass_npz(out / "amass" / feat_p, dur, fps, rng)
            order = list(rng.permutation(names))
            frame_ann = {"labels": frame_labels(dur, rng, order)} if k % 4 != 3 else None
            rows[sid] = {"babel_sid": sid, "feat_p": feat_p, "dur": round(dur, 3),
                         "seq_ann": {"labels": [{"proc_label": order[0], "raw_label": order[0],
                                                 "act_cat": [order[0]], "seg_id": f"q{k}"}]},
                         "frame_ann": frame_ann}
        (out / "babel" / f"{split}.json").write_text(json.dumps(rows, indent=1))
        sids[split] = list(rows)
    return {"sids": sids, "babel": str(out / "babel"), "amass": str(out / "amass"),
            "labels": str(out / "babel_label.py")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export babel-synthetic", description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--sequences", type=int, default=8, help="train rows (val: a quarter, at least 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", default="8,14", help="min,max duration of a row")
    args = ap.parse_args(argv)
    lo, hi = (float(x) for x in args.seconds.split(","))
    print(json.dumps(write(args.out, args.sequences, args.seed, (lo, hi))))
    return 0
