"""Train / val / test splits by TAKE, and the distinct boundaries each split holds (issue #14).

A take is (dataset, content, style) with all its numbered repetitions: in dataset 2 the clips of one
take are joined into blocks of continuous motion, in dataset 1 each clip is its own block. A take is the
split unit, so no take (and no block) lies in two splits. (The first corpus split each BLOCK, so the
repetitions of one take landed in train and test both: `block_split_v1` keeps that rule, only to measure
how much of today's test split the models trained on it have seen.)

Boundary categories (`category`): a window is carved around one boundary between two segments of a
sequence; its category is
- `same_label`: two repetitions of one action meeting at a clip junction (label_p == label_c);
- `locomotion`: either side is a locomotion label (phases.LOCOMOTION);
- `stand_to_gesture`, `gesture_to_stand`: a rest phase (`stand`) and a gesture;
- `gesture_to_gesture`: two different gestures.
A boundary is identified by (sequence id, first transition frame) = (seq, start + len_p): every crop of
one boundary has the same transition (windows.py), so crops share the key.

Rule (`assign_splits`), deterministic, every take ordered by sha256 of its id:
1. Test takes the stand<->gesture boundaries first: walking the takes that have any, add one to test
   while test holds fewer than TEST_BOUNDARY_SHARE of all real stand<->gesture boundaries, skipping a
   take that would push test above MAX_BOUNDARY_SHARE or leave its stratum (dataset, content) no other
   take with such boundaries for training; if that does not reach the share, a second walk only keeps
   some take of the stratum for training.
2. Then per stratum with at least 3 takes, over the takes without stand<->gesture boundaries (those
   with windows first, then the rest, each group in sha256 order): test takes more until it holds
   TEST_FRAME_SHARE of the stratum's frames; val the next until VAL_FRAME_SHARE; the rest is train, and
   train always keeps at least one take. A stratum of 1 or 2 takes stays in train (its label is then
   absent from val/test; the reports name such labels).
"""

from __future__ import annotations

import hashlib
from collections import Counter, defaultdict
from dataclasses import dataclass

from .phases import LOCOMOTION, STAND

CATEGORIES = ("same_label", "stand_to_gesture", "gesture_to_stand", "gesture_to_gesture", "locomotion")
TEST_BOUNDARY_SHARE = 0.25
MAX_BOUNDARY_SHARE = 0.40
TEST_FRAME_SHARE = 0.10
VAL_FRAME_SHARE = 0.10
MIN_TAKES_HELD_OUT = 3


def category(label_p: str, label_c: str) -> str:
    """The boundary category of a (previous, next) label pair (module docstring)."""
    if label_p in LOCOMOTION or label_c in LOCOMOTION:
        return "locomotion"
    if label_p == label_c:
        return "same_label"
    if label_p == STAND:
        return "stand_to_gesture"
    if label_c == STAND:
        return "gesture_to_stand"
    return "gesture_to_gesture"


def boundary_key(window: dict) -> tuple[int, int]:
    """(sequence id, first transition frame): shared by every crop of one boundary."""
    return int(window["seq"]), int(window["start"]) + int(window["len_p"])


def take_id(dataset: int, content: str, style: str) -> str:
    return f"{dataset}:{content}:{style}"


def _order(ids) -> list[str]:
    return sorted(ids, key=lambda s: hashlib.sha256(s.encode()).hexdigest())


@dataclass
class TakeStats:
    """What the split rule needs of one (real) take."""
    take: str
    stratum: str  # dataset:content
    frames: int
    stand_gesture: int  # distinct stand<->gesture boundaries that yield windows
    boundaries: int = 0  # distinct boundaries of any category that yield windows


def assign_splits(takes: list[TakeStats]) -> dict[str, str]:
    """take id -> 'train' | 'val' | 'test' by the rule in the module docstring."""
    if len({t.take for t in takes}) != len(takes):
        raise ValueError("take_split.assign_splits: a take id appears twice")
    by_id = {t.take: t for t in takes}
    strata: dict[str, list[str]] = defaultdict(list)
    for t in takes:
        strata[t.stratum].append(t.take)
    strata = {k: _order(v) for k, v in strata.items()}
    split: dict[str, str] = {}
    total_sg = sum(t.stand_gesture for t in takes)
    test_sg = 0
    for strict in (True, False):  # first keep every stratum's rests in train; then only some take
        for tid in _order(t.take for t in takes if t.stand_gesture > 0):
            if test_sg >= TEST_BOUNDARY_SHARE * total_sg:
                break
            t = by_id[tid]
            left = [by_id[x] for x in strata[t.stratum] if x != tid and split.get(x) is None]
            keeps = any(x.stand_gesture for x in left) if strict else bool(left)
            if tid in split or not keeps or test_sg + t.stand_gesture > MAX_BOUNDARY_SHARE * total_sg:
                continue
            split[tid] = "test"
            test_sg += t.stand_gesture
    for stratum, ids in sorted(strata.items()):
        total = sum(by_id[i].frames for i in ids)
        # stand<->gesture takes were placed by step 1 only; of the rest, takes with windows first
        ids = ([i for i in ids if by_id[i].boundaries and not by_id[i].stand_gesture]
               + [i for i in ids if not by_id[i].boundaries] + [i for i in ids if by_id[i].stand_gesture])
        if len(ids) >= MIN_TAKES_HELD_OUT:
            for name, share in (("test", TEST_FRAME_SHARE), ("val", VAL_FRAME_SHARE)):
                for tid in ids:
                    held = sum(by_id[i].frames for i in ids if split.get(i) == name)
                    if held >= share * total:
                        break
                    free = [i for i in ids if i not in split]
                    if tid not in split and len(free) > 1 and not by_id[tid].stand_gesture:
                        split[tid] = name
        for tid in ids:
            split.setdefault(tid, "train")
    return split


def block_split_v1(blocks: list[tuple[str, str]]) -> dict[str, str]:
    """The first corpus split, by BLOCK: (block id, stratum) -> per stratum, blocks in sha256 order of
    their id, position i is train if i % 10 < 8, val if 8, test if 9. Kept to measure leakage only."""
    by: dict[str, list[str]] = defaultdict(list)
    for bid, stratum in blocks:
        by[stratum].append(bid)
    out = {}
    for ids in by.values():
        for i, bid in enumerate(_order(ids)):
            out[bid] = "train" if i % 10 < 8 else ("val" if i % 10 == 8 else "test")
    return out


def distinct_boundaries(windows: list[dict], sequences: list[dict], split_field: str = "split",
                        mirrored: bool = False) -> dict[str, dict[str, int]]:
    """{split: {category: number of distinct boundaries}} over the (real, by default) windows."""
    seen: dict[str, set] = defaultdict(set)
    for w in windows:
        if bool(w["mirrored"]) != mirrored:
            continue
        sp = sequences[w["seq"]][split_field]
        seen[sp].add((category(w["label_p"], w["label_c"]),) + boundary_key(w))
    out = {}
    for sp, keys in sorted(seen.items()):
        c = Counter(k[0] for k in keys)
        out[sp] = {cat: int(c.get(cat, 0)) for cat in CATEGORIES}
    return out


def leakage(windows: list[dict], sequences: list[dict], split: str = "test") -> dict:
    """How much of `split` (new, by take) the first block split put in train: distinct boundaries of
    real windows, overall and per category, and takes shared between the splits (must be 0)."""
    keys = {(category(w["label_p"], w["label_c"]),) + boundary_key(w) for w in windows
            if not w["mirrored"] and sequences[w["seq"]]["split"] == split}
    in_old_train = [k for k in keys if sequences[k[1]].get("split_v1") == "train"]
    takes = defaultdict(set)
    for s in sequences:
        takes[s["take"]].add(s["split"])
    per_cat = Counter(k[0] for k in keys)
    old_cat = Counter(k[0] for k in in_old_train)
    return {"boundaries": len(keys), "in_v1_train": len(in_old_train),
            "share_in_v1_train": round(len(in_old_train) / len(keys), 4) if keys else None,
            "per_category": {c: [int(old_cat.get(c, 0)), int(per_cat.get(c, 0))] for c in CATEGORIES},
            "takes_in_several_splits": sum(1 for v in takes.values() if len(v) > 1)}


def split_summary(windows: list[dict], sequences: list[dict]) -> dict:
    """What reports/corpus.md says about the splits: distinct boundaries per split and category (this
    split and the first block split), the test share of stand<->gesture boundaries, takes per split,
    labels without real windows in a split, and the v1 leakage into today's test split."""
    real = [s for s in sequences if not s["mirrored"]]
    takes = {s["take"]: s["split"] for s in real}
    out = {"rule": "by take (export/take_split.py)", "takes": dict(Counter(takes.values())),
           "distinct_boundaries": distinct_boundaries(windows, sequences)}
    sg = {sp: c["stand_to_gesture"] + c["gesture_to_stand"] for sp, c in out["distinct_boundaries"].items()}
    out["test_share_stand_gesture"] = round(sg.get("test", 0) / max(1, sum(sg.values())), 4)
    labels_c = defaultdict(set)
    for w in windows:
        if not w["mirrored"]:
            labels_c[sequences[w["seq"]]["split"]].add(w["label_c"])
    all_c = set().union(*labels_c.values()) if labels_c else set()
    out["window_labels_missing"] = {sp: sorted(all_c - labels_c.get(sp, set())) for sp in ("train", "val", "test")}
    if all("split_v1" in s for s in sequences):
        out["distinct_boundaries_v1"] = distinct_boundaries(windows, sequences, "split_v1")
        out["test_seen_by_v1_models"] = leakage(windows, sequences)
    return out


def summary_markdown(s: dict) -> list[str]:
    """Markdown lines for split_summary's dict."""
    def table(counts: dict) -> list[str]:
        rows = ["| split | " + " | ".join(CATEGORIES) + " | all |", "|---" * (len(CATEGORIES) + 2) + "|"]
        for sp in ("train", "val", "test"):
            c = counts.get(sp, {})
            rows.append(f"| {sp} | " + " | ".join(str(c.get(k, 0)) for k in CATEGORIES) + f" | {sum(c.values())} |")
        return rows
    md = [f"Split rule: {s['rule']}; takes per split {s['takes']}. Distinct boundaries (one per boundary, whatever "
          "its number of crops; real clips only) per split and category:", ""] + table(s["distinct_boundaries"])
    md += ["", f"The test split holds {100 * s['test_share_stand_gesture']:.1f}% of the real stand<->gesture boundaries "
           f"(rule: at least {100 * TEST_BOUNDARY_SHARE:.0f}%). Labels that are S_c of no real window, per split: "
           + "; ".join(f"{sp}: {', '.join(v) or 'none'}" for sp, v in s["window_labels_missing"].items()) + ".", ""]
    if "distinct_boundaries_v1" in s:
        lk = s["test_seen_by_v1_models"]
        md += ["For comparison, the first split (by block, `split_v1`), which the bundled models were trained on:", ""]
        md += table(s["distinct_boundaries_v1"])
        md += ["", f"Of today's {lk['boundaries']} distinct test boundaries, {lk['in_v1_train']} "
               f"({100 * (lk['share_in_v1_train'] or 0):.1f}%) lie in blocks that `split_v1` put in train, so models "
               "trained on `split_v1` have seen them (per category, seen / all: "
               + ", ".join(f"{k} {a}/{b}" for k, (a, b) in lk["per_category"].items()) + f"). Takes in several splits "
               f"today: {lk['takes_in_several_splits']}.", ""]
    return md
