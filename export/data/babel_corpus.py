"""The training corpus from BABEL + AMASS: the same folder format as the Bandai-Namco build
(docs/corpus_format.md, section "BABEL corpus"), at 20 fps.

    python -m export babel-corpus --babel babel_v1.0_release --amass AMASS --labels MultiAct_RELEASE \
        [--out export/.cache/babel_corpus] [--no-label-over-twenty] [--min-frames 20]

--labels is the user's babel_label.py (or the MultiAct_RELEASE root holding it). Everything read is
the user's licensed data; the folder written is derived from it and must never be committed.

Per release row (train.json -> split train, val.json -> split val; BABEL's test labels are not public):
1. the AMASS file <amass>/<feat_p> is read and resampled to 20 fps (export/data/amass.py);
2. its labels become segments [round(start_t * 20), round(end_t * 20)) (seq_ann labels: the whole
   sequence), labelled by proc_label; start == end segments are dropped;
3. windows, as the official sampler (data/datasets/BABEL.py, "adjacent_two"): two adjacent
   non-transition segments give the carved transition of export/data/windows.py (kind "phase", or
   "junction" for two adjacent segments of one label); prev | transition | next, with BABEL's own
   transition segment between, gives a window whose T is that segment (kind "transition");
   windows under MIN_WINDOW frames are dropped (the official min_input_len);
4. label_over_twenty (default, as the official training): only windows whose two labels are among
   the 53 labels of label_over_twenty are kept, and only those labels are the corpus's labels.
   Without it, every label of the map that a kept segment carries is a label.
Bad input is named and counted, and the build goes on: MissingAmassFile (feat_p not under --amass),
AmassError (unreadable file), LabelOutsideMap (a proc_label the map lacks: that segment is dropped),
SequenceTooShort (fewer than --min-frames frames at 20 fps: the sequence is dropped). The counts and the
first messages of each are in build_info.json ("problems") and report.{json,md} of the folder.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ..paths import CACHE
from . import amass as amass_mod
from . import babel as babel_mod
from . import windows as win
from .phases import Segment

FPS = amass_mod.FPS
FORMAT_VERSION = 1
MIN_WINDOW = 20        # frames: the official min_input_len (shorter windows are dropped)
MIN_SEQUENCE = 20      # frames at 20 fps: shorter sequences are SequenceTooShort
STYLE = "none"         # BABEL has no styles
DEFAULT_OUT = CACHE / "babel_corpus"
EXAMPLES = 20          # messages kept per problem kind
LICENSE = ("Derived from the user's BABEL annotations and AMASS motion (SMPL-H): the BABEL, AMASS and "
           "SMPL-H licences apply; never redistributed or committed.")
ATTRIBUTION = ("BABEL: Punnakkal, Chandrasekaran, Athanasiou, Quiros-Ramirez, Black. BABEL: Bodies, Action "
               "and Behavior with English Labels. CVPR 2021. AMASS: Mahmood, Ghorbani, Troje, Pons-Moll, "
               "Black. AMASS: Archive of Motion Capture as Surface Shapes. ICCV 2019.")
PROBLEM_KINDS = ("MissingAmassFile", "AmassError", "LabelOutsideMap", "SequenceTooShort")


class SequenceTooShort(babel_mod.BabelError):
    """A sequence with fewer frames at 20 fps than the shortest window."""


class Problems:
    """Named bad inputs, counted by kind, with the first EXAMPLES messages of each."""

    def __init__(self):
        self.counts = {k: 0 for k in PROBLEM_KINDS}
        self.examples: dict[str, list[str]] = {k: [] for k in PROBLEM_KINDS}

    def add(self, err: Exception) -> None:
        kind = type(err).__name__
        self.counts[kind] = self.counts.get(kind, 0) + 1
        ex = self.examples.setdefault(kind, [])
        if len(ex) < EXAMPLES:
            ex.append(str(err))

    def as_dict(self) -> dict:
        return {"counts": dict(self.counts), "examples": {k: v for k, v in self.examples.items() if v}}


def segments_of(seq: babel_mod.BabelSequence, frames: int, labels: babel_mod.LabelMap,
                problems: Problems) -> list[dict]:
    """The sequence's segments at 20 fps, sorted: {start, end, label, transition, babel_id}."""
    out = []
    for i, lab in enumerate(seq.labels):
        try:
            bid = labels.check(lab.proc_label, f"{seq.split}.json[{seq.sid}] segment {i}")
        except babel_mod.LabelOutsideMap as e:
            problems.add(e)
            continue
        if seq.frame_level:
            s, e = int(round(lab.start_t * FPS)), min(int(round(lab.end_t * FPS)), frames)
        else:
            s, e = 0, frames
        if e - s > 0:
            out.append({"start": s, "end": e, "label": lab.proc_label, "transition": lab.is_transition,
                        "babel_id": bid})
    out.sort(key=lambda g: (g["start"], g["end"], g["label"]))
    return out


def sequence_windows(segs: list[dict]) -> list[win.Window]:
    """Windows of one sequence's (frame-level) segments: adjacent pairs and prev | transition | next."""
    seg = lambda g: Segment(g["start"], g["end"], g["label"])  # noqa: E731
    actions = [g for g in segs if not g["transition"]]
    trans = [g for g in segs if g["transition"]]
    by_start: dict[int, list[dict]] = {}
    for g in actions:
        by_start.setdefault(g["start"], []).append(g)
    out: list[win.Window] = []
    for a in actions:
        for b in by_start.get(a["end"], []):
            out += win.boundary_windows(seg(a), seg(b), junction=a["label"] == b["label"])
    ends: dict[int, list[dict]] = {}
    for g in actions:
        ends.setdefault(g["end"], []).append(g)
    for t in trans:
        for a in ends.get(t["start"], []):
            for b in by_start.get(t["end"], []):
                out += win.transition_windows(seg(a), seg(t), seg(b))
    return [w for w in out if w.length >= MIN_WINDOW]


class _MotionWriter:
    """Appends (F, 315) float32 blocks to a raw file, then turns it into motion.npy (no full copy in memory)."""

    def __init__(self, out: Path):
        self.raw_path = out / "motion.raw"
        self.f = open(self.raw_path, "wb")
        self.frames = 0

    def add(self, frames: np.ndarray) -> int:
        start = self.frames
        self.f.write(np.ascontiguousarray(frames, dtype=np.float32).tobytes())
        self.frames += frames.shape[0]
        return start

    def finish(self, path: Path) -> None:
        self.f.close()
        raw = np.memmap(self.raw_path, dtype=np.float32, mode="r", shape=(self.frames, 315)) if self.frames else \
            np.zeros((0, 315), np.float32)
        out = np.lib.format.open_memmap(path, mode="w+", dtype=np.float32, shape=(self.frames, 315))
        for i in range(0, self.frames, 1 << 16):
            out[i:i + (1 << 16)] = raw[i:i + (1 << 16)]
        out.flush()
        del out, raw
        self.raw_path.unlink()


def build(release: Path, amass_root: Path, label_file: Path, out: Path, label_over_twenty: bool = True,
          min_frames: int = MIN_SEQUENCE, splits: tuple[str, ...] = babel_mod.SPLITS, log=print) -> dict:
    """Build the corpus folder; returns the report (also written to build_info.json and report.*)."""
    t0 = time.time()
    labels = babel_mod.read_label_map(label_file)
    rows = [s for split in splits for s in babel_mod.read_release(release, split)]
    out.mkdir(parents=True, exist_ok=True)
    problems = Problems()
    writer = _MotionWriter(out)
    sequences, raw_windows = [], []
    for seq in rows:
        try:
            motion = amass_mod.read_amass(Path(amass_root) / seq.feat_p)
            frames = amass_mod.to_frames(motion)
            if frames.shape[0] < min_frames:
                raise SequenceTooShort(f"babel_corpus: {seq.split}.json[{seq.sid}] ({seq.feat_p}) has "
                                       f"{frames.shape[0]} frames at {FPS} fps, fewer than {min_frames}")
        except (amass_mod.AmassError, SequenceTooShort) as e:
            problems.add(e)
            continue
        segs = segments_of(seq, frames.shape[0], labels, problems)
        sid = len(sequences)
        start = writer.add(frames)
        sequences.append({
            "id": sid, "name": seq.sid, "babel_sid": seq.sid, "feat_p": seq.feat_p, "start": start,
            "length": int(frames.shape[0]), "split": seq.split, "dataset": "babel", "mirrored": False,
            "style": STYLE, "take": f"babel:{seq.sid}", "block": seq.sid, "clips": [seq.feat_p],
            "clip_ranges": [[0, int(frames.shape[0])]], "junctions": [], "ground_shift_m": 0.0,
            "source_fps": motion.fps, "gender": motion.gender, "betas": [round(float(b), 6) for b in motion.betas],
            "frame_level": seq.frame_level, "segments": segs})
        if seq.frame_level:
            raw_windows += [(sid, w) for w in sequence_windows(segs)]
    writer.finish(out / "motion.npy")
    if label_over_twenty:
        used = sorted(labels.over_twenty)
    else:
        used = sorted({g["label"] for s in sequences for g in s["segments"] if not g["transition"]})
    keep = set(used)
    windows, not_used = [], 0
    for sid, w in raw_windows:
        if w.label_p not in keep or w.label_c not in keep:
            not_used += 1
            continue
        s = sequences[sid]
        windows.append({**w.as_dict(), "seq": sid, "style": STYLE, "gap_root_cm": 0.0, "gap_pose_cm": 0.0,
                        "split": s["split"], "mirrored": False, "dataset": "babel",
                        "babel_ids": [labels.ids[w.label_p], labels.ids[w.label_c]]})
    segments = [{"seq": s["id"], "start": g["start"], "length": g["end"] - g["start"], "label": g["label"],
                 "style": STYLE, "split": s["split"], "mirrored": False, "dataset": "babel"}
                for s in sequences for g in s["segments"] if not g["transition"] and g["label"] in keep]
    kinds: dict[str, dict[str, int]] = {}
    for w in windows:
        k = kinds.setdefault(w["split"], {})
        k[w["kind"]] = k.get(w["kind"], 0) + 1
    report = {
        "rows": {sp: sum(1 for r in rows if r.split == sp) for sp in splits},
        "sequences": {sp: sum(1 for s in sequences if s["split"] == sp) for sp in splits},
        "minutes": {sp: round(sum(s["length"] for s in sequences if s["split"] == sp) / FPS / 60, 2) for sp in splits},
        "windows": kinds, "windows_label_not_used": not_used,
        "segments": {sp: sum(1 for g in segments if g["split"] == sp) for sp in splits},
        "labels": len(used), "problems": problems.as_dict(), "build_s": round(time.time() - t0, 1),
    }
    info = {"format": "multiact-corpus", "source": "babel", "version": FORMAT_VERSION, "fps": FPS,
            "window": win.MAX_LEN, "frame_dim": 315, "frames": writer.frames,
            "label_file": labels.source, "label_over_twenty": label_over_twenty,
            "babel_ids": {name: labels.ids[name] for name in used},
            "min_window": MIN_WINDOW, "min_sequence": min_frames,
            "body": {"name": "SMPL-H (the user's; joint rotations relative to its T-pose rest)"},
            "report": report, "license": LICENSE, "attribution": ATTRIBUTION}
    _dump(out / "sequences.json", sequences)
    _dump(out / "windows.json", windows)
    _dump(out / "segments.json", segments)
    _dump(out / "labels.json", {"labels": used, "styles": [STYLE],
                                "babel_ids": {name: labels.ids[name] for name in used}})
    _dump(out / "build_info.json", info)
    (out / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    (out / "report.md").write_text(report_markdown(report))
    log(f"babel_corpus: {out}: {len(sequences)} sequences, {writer.frames} frames, {len(windows)} windows, "
        f"{len(used)} labels; problems {problems.counts} ({report['build_s']} s)")
    return report


def report_markdown(r: dict) -> str:
    lines = ["# BABEL corpus", "", "| split | release rows | sequences | minutes | windows (by kind) | segments |",
             "|---|---|---|---|---|---|"]
    for sp in r["rows"]:
        kinds = ", ".join(f"{k} {v}" for k, v in sorted(r["windows"].get(sp, {}).items())) or "0"
        lines.append(f"| {sp} | {r['rows'][sp]} | {r['sequences'][sp]} | {r['minutes'][sp]} | {kinds} | "
                     f"{r['segments'][sp]} |")
    lines += ["", f"Labels: {r['labels']}. Windows left out because a label is not a corpus label: "
              f"{r['windows_label_not_used']}.", "", "## Bad input (each skipped, the build went on)", "",
              "| problem | count | first messages |", "|---|---|---|"]
    for kind, n in r["problems"]["counts"].items():
        ex = "<br>".join(m.replace("|", "\\|") for m in r["problems"]["examples"].get(kind, [])[:3])
        lines.append(f"| {kind} | {n} | {ex} |")
    return "\n".join(lines) + "\n"


def _dump(path: Path, obj) -> None:
    path.write_text(json.dumps(obj, indent=None, separators=(",", ":"), sort_keys=True) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export babel-corpus", description=__doc__.split("\n")[0])
    ap.add_argument("--babel", type=Path, required=True, help="BABEL release folder (train.json, val.json)")
    ap.add_argument("--amass", type=Path, required=True, help="AMASS root (feat_p paths are relative to it)")
    ap.add_argument("--labels", type=Path, required=True, help="babel_label.py, or the MultiAct_RELEASE root")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--label-over-twenty", action=argparse.BooleanOptionalAction, default=True,
                    help="keep only the 53 labels of label_over_twenty (official training; default on)")
    ap.add_argument("--min-frames", type=int, default=MIN_SEQUENCE, help="shortest sequence kept, frames at 20 fps")
    ap.add_argument("--splits", default="train,val")
    args = ap.parse_args(argv)
    report = build(args.babel, args.amass, args.labels, args.out, args.label_over_twenty, args.min_frames,
                   tuple(s for s in args.splits.split(",") if s))
    print(json.dumps({"problems": report["problems"]["counts"], "windows": report["windows"]}))
    return 0
