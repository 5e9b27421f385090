"""Training windows beside the real boundaries (issue #15): continuations and synthesized transitions.

The real boundaries (windows.json) hold only stand <-> gesture changes and same-label clip junctions, so
eleven labels (every locomotion label among them) never were S_c of a MACVAE window. Two more kinds,
written to their own files so the evaluation (which reads windows.json) never sees them:

- continuation (continuation.json, rows as windows.json with kind "continuation"): a long single-label
  segment cut at arbitrary frames b: S_p = [b - l_p, b), T = [b, b + l_t), S_c = [b + l_t, b + l_t + l_c),
  all inside the segment, label_p = label_c. Per label, cut points are spread so each label gets about
  CONTINUATION_PER_LABEL windows (stride >= MIN_STRIDE frames; seeded by the sequence and segment).
  Only train and val sequences; none spans a clip junction whose gap exceeds MAX_JUNCTION_GAP_CM.
- synthetic (synthetic.json + synthetic_motion.npy, kind "synthetic"): pose-matched splices
  (export/data/splice.py) of two TRAIN segments for the label pairs the data lacks: gesture -> gesture,
  locomotion <-> stand, locomotion <-> gesture and locomotion -> another locomotion; SYNTHETIC_PER_PAIR
  per ordered pair, sources drawn with a fixed seed. Each row: start into synthetic_motion.npy, lengths
  (S_p = the end of A, T = the BLEND inertialized frames, S_c = aligned B), labels, style (of B),
  `category`, `synthetic: true`, the sources and the match cost. Split "train" only: never evaluated.

Junction windows whose gap exceeds MAX_JUNCTION_GAP_CM are left out of training (`junction_ok`): the
gap sits inside T, and a model taught on it learns to pop.
"""

from __future__ import annotations

import json
import zlib
from collections import Counter, defaultdict
from pathlib import Path
from typing import Callable

import numpy as np

from .phases import LOCOMOTION, STAND
from .splice import BLEND, splice

CONTINUATION_PER_LABEL = 400
MIN_STRIDE = 4
MIN_PREV, MAX_PREV = 10, 60
MIN_CURR, MAX_CURR = 30, 90
TRANS_RANGE = (2, 6)  # l_t drawn in [2, 6)
SYNTHETIC_PER_PAIR = 4
SYN_MIN_PREV, SYN_MIN_CURR, SYN_MAX_PREV = 10, 30, 60
MAX_JUNCTION_GAP_CM = 1.5
WINDOW = 120
KINDS = ("gesture_to_gesture", "locomotion_to_stand", "stand_to_locomotion", "locomotion_to_gesture",
         "gesture_to_locomotion", "locomotion_to_locomotion")


def synthetic_category(label_p: str, label_c: str) -> str | None:
    """Which synthesized kind a (previous, next) label pair is, or None if the data has it / it is not made."""
    if label_p == label_c:
        return None
    lp, lc = label_p in LOCOMOTION, label_c in LOCOMOTION
    if lp and lc:
        return "locomotion_to_locomotion"
    if lp:
        return "locomotion_to_stand" if label_c == STAND else "locomotion_to_gesture"
    if lc:
        return "stand_to_locomotion" if label_p == STAND else "gesture_to_locomotion"
    if STAND in (label_p, label_c):
        return None  # real stand <-> gesture boundaries exist
    return "gesture_to_gesture"


def junction_ok(window: dict, max_gap_cm: float = MAX_JUNCTION_GAP_CM) -> bool:
    """False for a junction window whose clip gap is visible (root or pose gap above max_gap_cm)."""
    return window.get("kind") != "junction" or (window["gap_root_cm"] <= max_gap_cm
                                                 and window["gap_pose_cm"] <= max_gap_cm)


def _rng(*keys) -> np.random.Generator:
    return np.random.default_rng(zlib.crc32(json.dumps(keys).encode()))


def _gappy(seq: dict, max_gap_cm: float) -> list[int]:
    return [j["frame"] for j in seq["junctions"] if j["root_cm"] > max_gap_cm or j["pose_cm"] > max_gap_cm]


def continuation_windows(sequences: list[dict], splits=("train", "val"),
                         per_label: int = CONTINUATION_PER_LABEL,
                         max_gap_cm: float = MAX_JUNCTION_GAP_CM) -> list[dict]:
    """Continuation rows (module docstring) for every segment long enough, all labels."""
    need = MIN_PREV + TRANS_RANGE[1] + MIN_CURR
    usable: dict[str, int] = Counter()
    segs = []
    for s in sequences:
        if s["split"] not in splits:
            continue
        for g in s["segments"]:
            n = g["end"] - g["start"]
            if n >= need:
                usable[g["label"]] += n - need + 1
                segs.append((s, g))
    stride = {lab: max(MIN_STRIDE, u // per_label) for lab, u in usable.items()}
    out = []
    for s, g in segs:
        bad = _gappy(s, max_gap_cm)
        rng = _rng(s["id"], g["start"])
        step = stride[g["label"]]
        b = g["start"] + MIN_PREV + int(rng.integers(0, step))
        while b + TRANS_RANGE[1] + MIN_CURR <= g["end"]:
            lt = int(rng.integers(*TRANS_RANGE))
            lp = int(rng.integers(MIN_PREV, min(MAX_PREV, b - g["start"]) + 1))
            lc = min(g["end"] - b - lt, WINDOW - lp - lt, int(rng.integers(MIN_CURR, MAX_CURR + 1)))
            start = b - lp
            if lc >= MIN_CURR and not any(start < j < b + lt + lc for j in bad):
                out.append({"seq": s["id"], "start": start, "len_p": lp, "len_t": lt, "len_c": lc,
                            "label_p": g["label"], "label_c": g["label"], "boundary": b, "style": s["style"],
                            "kind": "continuation", "gap_root_cm": 0.0, "gap_pose_cm": 0.0, "split": s["split"],
                            "mirrored": s["mirrored"], "dataset": s["dataset"]})
            b += step
    return out


def synthetic_windows(sequences: list[dict], motion: np.ndarray, joints: Callable[[np.ndarray], np.ndarray],
                      labels: list[str], per_pair: int = SYNTHETIC_PER_PAIR,
                      log: Callable[[str], None] = print) -> tuple[list[dict], np.ndarray]:
    """Synthetic rows and their motion (F_syn, 315) for every ordered pair synthetic_category names."""
    by_label: dict[str, list[tuple[dict, dict]]] = defaultdict(list)
    for s in sequences:
        if s["split"] != "train":
            continue
        for g in s["segments"]:
            by_label[g["label"]].append((s, g))
    rows, parts, cursor = [], [], 0
    for lab_p in labels:
        for lab_c in labels:
            cat = synthetic_category(lab_p, lab_c)
            if cat is None:
                continue
            a_pool = [x for x in by_label[lab_p] if x[1]["end"] - x[1]["start"] > SYN_MIN_PREV]
            b_pool = [x for x in by_label[lab_c] if x[1]["end"] - x[1]["start"] >= SYN_MIN_CURR + BLEND + 2]
            if not a_pool or not b_pool:
                continue
            rng = _rng(lab_p, lab_c)
            for _ in range(per_pair):
                sa, ga = a_pool[int(rng.integers(len(a_pool)))]
                sb, gb = b_pool[int(rng.integers(len(b_pool)))]
                ma = np.asarray(motion[sa["start"] + ga["start"]: sa["start"] + ga["end"]], dtype=np.float32)
                mb = np.asarray(motion[sb["start"] + gb["start"]: sb["start"] + gb["end"]], dtype=np.float32)
                sp = splice(ma, mb, joints, SYN_MIN_PREV, SYN_MIN_CURR)
                lp = min(SYN_MAX_PREV, sp.cut_a + 1)
                lc = min(len(sp.frames) - BLEND, WINDOW - lp - BLEND)
                seq = np.concatenate([ma[sp.cut_a + 1 - lp: sp.cut_a + 1], sp.frames[:BLEND + lc]])  # (L, 315)
                rows.append({"start": cursor, "len_p": lp, "len_t": BLEND, "len_c": lc, "label_p": lab_p,
                             "label_c": lab_c, "style": sb["style"], "kind": "synthetic", "synthetic": True,
                             "category": cat, "split": "train", "mirrored": bool(sb["mirrored"]),
                             "dataset": sb["dataset"], "gap_root_cm": 0.0, "gap_pose_cm": 0.0,
                             "source": {"seq_a": sa["id"], "frame_a": ga["start"] + sp.cut_a,
                                        "seq_b": sb["id"], "frame_b": gb["start"] + sp.cut_b},
                             "match_cost": round(sp.cost, 5)})
                parts.append(seq)
                cursor += len(seq)
    log(f"extra_windows: {len(rows)} synthetic transitions over "
        f"{len({(r['label_p'], r['label_c']) for r in rows})} label pairs")
    motion_out = np.concatenate(parts).astype(np.float32) if parts else np.zeros((0, 315), np.float32)
    return rows, motion_out


def write(out: Path, sequences: list[dict], motion: np.ndarray, joints: Callable[[np.ndarray], np.ndarray],
          labels: list[str], log: Callable[[str], None] = print) -> dict:
    """Write continuation.json, synthetic.json, synthetic_motion.npy into the corpus folder; counts."""
    cont = continuation_windows(sequences)
    syn, syn_motion = synthetic_windows(sequences, motion, joints, labels, log=log)
    dump = lambda p, o: p.write_text(json.dumps(o, separators=(",", ":"), sort_keys=True) + "\n")  # noqa: E731
    dump(out / "continuation.json", cont)
    dump(out / "synthetic.json", syn)
    np.save(out / "synthetic_motion.npy", syn_motion)
    return counts(cont, syn)


def counts(cont: list[dict], syn: list[dict]) -> dict:
    """What reports/corpus.md tabulates: continuation windows per label and split, synthetic per kind."""
    per_label: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for r in cont:
        per_label[r["label_c"]][r["split"]] += 1
    return {"continuation": {k: dict(v) for k, v in sorted(per_label.items())},
            "synthetic": dict(sorted(Counter(r["category"] for r in syn).items())),
            "synthetic_pairs": len({(r["label_p"], r["label_c"]) for r in syn})}
