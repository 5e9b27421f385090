"""Build the training corpus: `python -m export corpus` (docs/corpus_format.md describes the output).

Bandai-Namco BVH (30 fps, 22 joints) -> takes of continuous clips -> 20 fps -> our body (retarget)
-> rest phases labelled `stand` -> left-right mirrored copies -> windows [S_p, T, S_c] and
single-action segments -> train/val/test splits -> export/.cache/corpus/ + reports/corpus.{json,md}.

Takes: a take is (dataset, content, style) with its numbered repetitions. In dataset 2, clips n and
n+1 of one take are joined when their junction gap is below the thresholds in junctions.py, into
blocks of at most BLOCK_CLIPS clips; dataset 1 clips stand alone. A sequence = one block of joined clips.
Splits: by take (export/data/take_split.py: no take in two splits, the test split holds at least a quarter
of the real stand<->gesture boundaries); mirrored copies follow their source's split. `split_v1` keeps
the first build's split by block (for measuring what models trained on it have seen).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from .. import paths
from ..geometry import frame as frame_mod
from . import extra_windows, junctions, phases, retarget as rt, take_split, windows as win
from .archive import ARCHIVES, Clip, read_archive
from .bvh import forward_kinematics, local_transforms
from .mirror import mirror_label, mirror_rotations
from .resample import resample_motion
from .retarget_metrics import retarget_metrics

DEFAULT_DATA, DEFAULT_OUT, DEFAULT_BODY, DEFAULT_REPORTS = paths.DATA, paths.CORPUS, paths.BODY, paths.REPORTS
REPO = paths.REPO
FPS = 20.0
SOURCE_FPS = 30.0
BLOCK_CLIPS = 10
FORMAT_VERSION = 1


def _log(msg: str) -> None:
    print(f"[corpus {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def source_motion(clips: list[Clip]):
    """Concatenate clips' local channels at 30 fps, resample to 20 fps, FK -> SourceMotion and
    the 20 fps frame ranges of each clip."""
    trans, rots, bounds = [], [], [0]
    for c in clips:
        fps = round(c.bvh.fps, 3)
        if abs(fps - SOURCE_FPS) > 1e-3:
            raise ValueError(f"corpus: {c.name} is {fps} fps, expected {SOURCE_FPS}")
        t, r = local_transforms(_f64(c.bvh))
        trans.append(t)
        rots.append(r)
        bounds.append(bounds[-1] + t.shape[0])
    t20, r20 = resample_motion(np.concatenate(trans), np.concatenate(rots), SOURCE_FPS, FPS)
    gp, gr = forward_kinematics(clips[0].bvh.parents, t20, r20)
    step = SOURCE_FPS / FPS
    n = t20.shape[0]
    ranges = [(min(n, math.ceil(a / step - 1e-9)), min(n, math.ceil(b / step - 1e-9))) for a, b in zip(bounds, bounds[1:])]
    ranges[-1] = (ranges[-1][0], n)
    return rt.source_from_fk(clips[0].bvh.names, gp, gr), ranges


def _f64(bvh):
    from .bvh import Bvh
    return Bvh(bvh.names, bvh.parents, bvh.offsets, bvh.channels, bvh.frame_time,
               bvh.motion.astype(np.float64), bvh.end_sites, bvh.source)


def calibrate(clips: list[Clip]) -> tuple[rt.Calibration, dict]:
    terms, srcs = [], []
    for c in clips:
        src, _ = source_motion([c])
        terms.append(rt.calibration_terms(src))
        srcs.append(src)
    cal = rt.finish_calibration(terms)
    spread = defaultdict(lambda: [0.0, 0])
    for s in srcs:
        for k, (a, n) in rt.calibration_spread(cal, s).items():
            spread[k][0] += a
            spread[k][1] += n
    info = {k: {"axis": [round(float(x), 4) for x in cal.axes[k]], "frames": cal.frames[k],
                "mean_spread_deg": round(spread[k][0] / max(1, spread[k][1]), 2)} for k in cal.axes}
    return cal, info


def bone_lengths(clip: Clip, rest: np.ndarray) -> dict:
    """Source bone lengths (median over the clip, scaled by leg length, m) beside our body's."""
    src, _ = source_motion([clip])
    scale = rt.leg_length(rest) / (0.01 * rt.source_leg_length(src))
    j = rt.JOINT_INDEX
    pairs = {f"{b} -> {child}": (child, b, a, c) for b, (child, (a, c)) in rt.PRIMARY.items()}
    pairs["hip width"] = ("left_hip", "right_hip", "UpperLeg_R", "UpperLeg_L")
    pairs["shoulder width"] = ("left_shoulder", "right_shoulder", "UpperArm_R", "UpperArm_L")
    pairs["pelvis -> neck"] = ("neck", "pelvis", "Hips", "Neck")
    out = {}
    for name, (bc, bp, sa, sc) in pairs.items():
        ls = float(np.median(np.linalg.norm(src.p(sc) - src.p(sa), axis=-1))) * 0.01 * scale
        out[name] = {"source": round(ls, 3), "body": round(float(np.linalg.norm(rest[j[bc]] - rest[j[bp]])), 3)}
    return out


def plan_takes(clips: list[Clip]) -> tuple[list[list[Clip]], list[dict]]:
    """Group clips into blocks of joined clips; return the blocks and every candidate junction."""
    groups: dict[tuple, list[Clip]] = defaultdict(list)
    for c in clips:
        groups[(c.dataset, c.content, c.style)].append(c)
    blocks: list[list[Clip]] = []
    cands: list[dict] = []
    for key in sorted(groups):
        g = sorted(groups[key], key=lambda c: c.number)
        if key[0] == 1:
            blocks.extend([c] for c in g)
            continue
        run = [g[0]]
        for a, b in zip(g, g[1:]):
            join = False
            if b.number == a.number + 1:
                gap = junctions.junction_gap(a.bvh, b.bvh)
                step = junctions.frame_step(a.bvh)
                join = gap.joinable()
                cands.append({"first": a.name, "second": b.name, "content": a.content,
                              "root_cm": round(gap.root_cm, 3), "pose_cm": round(gap.pose_cm, 3),
                              "step_root_cm": round(step.root_cm, 3), "step_pose_cm": round(step.pose_cm, 3),
                              "joined": bool(join and len(run) < BLOCK_CLIPS), "continuous": bool(join)})
            if join and len(run) < BLOCK_CLIPS:
                run.append(b)
            else:
                blocks.append(run)
                run = [b]
        blocks.append(run)
    return blocks, cands


def _assign_splits(sequences: list[dict], block_ids: list[tuple[str, str]]) -> None:
    """Set every sequence's `split` by take (export/data/take_split.py) and `split_v1` (the first build's
    split by block, kept to measure what models trained on it have seen)."""
    stats: dict[str, list] = {}
    for s in sequences:
        if s["mirrored"]:
            continue
        segs = [phases.Segment(x["start"], x["end"], x["label"]) for x in s["segments"]]
        ws = win.sequence_windows(segs, junctions={j["frame"] for j in s["junctions"]})
        sg = {w.boundary for w in ws if take_split.category(w.label_p, w.label_c) in ("stand_to_gesture", "gesture_to_stand")}
        st = stats.setdefault(s["take"], [f"{s['dataset']}:{s['content']}", 0, 0, 0])
        st[1] += s["length"]
        st[2] += len(sg)
        st[3] += len({w.boundary for w in ws})
    by_take = take_split.assign_splits([take_split.TakeStats(t, *v) for t, v in sorted(stats.items())])
    v1 = take_split.block_split_v1(block_ids)
    for s in sequences:
        s["split"] = by_take[s["take"]]
        s["split_v1"] = v1[s["block"]]


def build(data: Path, out: Path, body_path: Path, reports: Path | None, jobs: int = 1) -> dict:
    from ..body.asset import load_body

    t_start = time.time()
    cpu_start = time.process_time()
    body = load_body(body_path)
    rest = body.rest_joints.astype(np.float64)
    sole_y = float(body.positions[:, 1].min())
    body_sha = hashlib.sha256(body_path.read_bytes()).hexdigest()
    clips: list[Clip] = []
    archive_info = {}
    timings: dict[str, float] = {}
    for ds, fname in ARCHIVES.items():
        t0 = time.time()
        cs, rep = read_archive(data / fname, ds)
        clips.extend(cs)
        archive_info[f"dataset-{ds}"] = {"file": fname, "clips": rep.clips, "frames_30fps": rep.frames_30fps,
                                         "broken": rep.broken, "label_mismatch": rep.label_mismatch}
        timings[f"read_dataset_{ds}_s"] = round(time.time() - t0, 1)
        _log(f"dataset {ds}: {rep.clips} clips, {rep.frames_30fps} frames, {len(rep.broken)} broken "
             f"({time.time() - t0:.0f} s)")
    clips.sort(key=lambda c: c.name)
    cal, cal_info = calibrate([c for c in clips if c.dataset == 1])
    bones = bone_lengths(next(c for c in clips if c.dataset == 1), rest)
    _log("calibrated limb twist axes on dataset 1")
    blocks, cands = plan_takes(clips)
    _log(f"{len(blocks)} blocks from {len(clips)} clips; {sum(c['joined'] for c in cands)} junctions joined")

    labels = sorted({c.content for c in clips} | {mirror_label(c.content) for c in clips} | {phases.STAND})
    styles = sorted({c.style for c in clips})
    block_ids = [(f"{b[0].name}+{len(b)}", f"{b[0].dataset}:{b[0].content}") for b in blocks]

    cand_of = {x["first"]: x for x in cands}
    motion_parts: list[np.ndarray] = []
    sequences: list[dict] = []
    clip_metrics: dict[str, dict] = {}
    cursor = 0
    t0 = time.time()
    for bi, (block, (bid, _stratum), done) in enumerate(zip(blocks, block_ids, _map_blocks(blocks, rest, cal, sole_y, jobs))):
        clip_metrics.update(done["metrics"])
        junc = []
        for (c1, c2), (a, _b) in zip(zip(block, block[1:]), done["ranges"][1:]):
            cand = cand_of[c1.name]
            junc.append({"frame": a, "root_cm": cand["root_cm"], "pose_cm": cand["pose_cm"]})
        segs = phases.split_at_junctions(done["segments"], [j["frame"] for j in junc])
        for mirrored, frames in ((False, done["frames"]), (True, done["frames_mirrored"])):
            sequences.append({
                "id": len(sequences), "name": bid + ("~m" if mirrored else ""), "start": cursor,
                "length": int(frames.shape[0]), "clips": [c.name for c in block],
                "clip_ranges": [list(r) for r in done["ranges"]], "take": take_split.take_id(block[0].dataset, block[0].content, block[0].style),
                "dataset": block[0].dataset, "content": mirror_label(block[0].content) if mirrored else block[0].content,
                "style": block[0].style, "mirrored": mirrored, "split": None, "block": bid, "junctions": junc,
                "ground_shift_m": round(done["ground_shift"], 5),
                "segments": [{"start": s.start, "end": s.end, "label": mirror_label(s.label) if mirrored else s.label}
                             for s in segs],
            })
            motion_parts.append(frames)
            cursor += frames.shape[0]
        if bi % 100 == 0:
            _log(f"block {bi}/{len(blocks)} ({time.time() - t0:.0f} s)")
    _log(f"retargeted {len(blocks)} blocks ({time.time() - t0:.0f} s)")
    timings["retarget_s"] = round(time.time() - t0, 1)

    _assign_splits(sequences, block_ids)
    wins, singles = _windows(sequences, labels, styles)
    motion = np.concatenate(motion_parts)  # (F_total, 315)
    out.mkdir(parents=True, exist_ok=True)
    np.save(out / "motion.npy", motion)
    _dump(out / "sequences.json", sequences)
    _dump(out / "windows.json", wins)
    _dump(out / "segments.json", singles)
    _dump(out / "labels.json", {"labels": labels, "styles": styles})
    info = {"format": "multiact-corpus", "version": FORMAT_VERSION, "fps": FPS, "window": win.MAX_LEN,
            "frame_dim": frame_mod.FRAME_DIM, "frames": int(motion.shape[0]),
            "body": {"file": str(body_path.relative_to(REPO)) if body_path.is_relative_to(REPO) else str(body_path),
                     "sha256": body_sha, "name": body.name},
            "archives": archive_info, "calibration": cal_info, "bone_lengths": bones,
            "thresholds": {"join_root_cm": junctions.JOIN_ROOT_CM, "join_pose_cm": junctions.JOIN_POSE_CM,
                           "rest_speed_m_s": phases.REST_SPEED, "rest_smooth": phases.SMOOTH,
                           "min_rest": phases.MIN_REST, "min_action": phases.MIN_ACTION,
                           "block_clips": BLOCK_CLIPS},
            "license": "CC BY-NC 4.0", "attribution": ATTRIBUTION}
    _dump(out / "build_info.json", info)
    _dump(out / "clip_metrics.json", {k: {kk: (round(v, 4) if isinstance(v, float) else v) for kk, v in m.items()}
                                      for k, m in sorted(clip_metrics.items())})
    _dump(out / "junctions.json", cands)
    t0 = time.time()
    extra = extra_windows.write(out, sequences, motion, joints_function(body), labels, _log)
    timings["extra_windows_s"] = round(time.time() - t0, 1)
    _log(f"extra windows: {sum(sum(v.values()) for v in extra['continuation'].values())} continuations, "
         f"{sum(extra['synthetic'].values())} synthetic transitions ({timings['extra_windows_s']:.0f} s)")
    build_s = time.time() - t_start
    _log(f"wrote {out} ({motion.shape[0]} frames, {len(wins)} windows) in {build_s:.0f} s")
    timings["build_s"] = round(build_s, 1)
    import resource
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    timings["cpu_s"] = round(time.process_time() - cpu_start + children.ru_utime + children.ru_stime, 1)
    timings["jobs"] = jobs
    timings["load_average_end"] = [round(x, 1) for x in os.getloadavg()]
    if reports is not None:
        from .corpus_report import write_reports
        write_reports(out, reports, timings)
    return {"info": info, "timings": timings}


ATTRIBUTION = ("Kobayashi, Liao, Inoue, Yojima, Takahashi. Motion Capture Dataset for Practical Use of "
               "AI-based Motion Editing and Stylization. arXiv:2306.08861, 2023. Bandai Namco Research Inc., "
               "CC BY-NC 4.0.")


_WORKER: dict = {}


def _init_worker(rest: np.ndarray, cal, sole_y: float) -> None:
    import torch
    torch.set_num_threads(1)  # one block per process; the pool gives the parallelism
    _WORKER.update(rest=rest, cal=cal, sole_y=sole_y)


def _retarget_block(block: list[Clip]) -> dict:
    """One block of joined clips -> its 20 fps frames (real and mirrored), per-clip metrics, segments."""
    rest, cal, sole_y = _WORKER["rest"], _WORKER["cal"], _WORKER["sole_y"]
    src, ranges = source_motion(block)
    res = rt.retarget(src, rest, cal, sole_y, FPS)
    metrics = {}
    for c, (a, b) in zip(block, ranges):
        m = retarget_metrics(_slice(res, a, b), rest, sole_y, FPS)
        m["frames"] = b - a
        metrics[c.name] = m
    segs = phases.sequence_segments(res.positions[:, :22], FPS, block[0].content)
    frames = frame_mod.pack(res.rotations, res.trans).numpy().astype(np.float32)  # (F, 315)
    r2, t2 = mirror_rotations(res.rotations, res.trans)
    mirrored = frame_mod.pack(np.ascontiguousarray(r2), np.ascontiguousarray(t2)).numpy().astype(np.float32)
    return {"frames": frames, "frames_mirrored": mirrored, "metrics": metrics, "segments": segs,
            "ranges": ranges, "ground_shift": res.ground_shift}


def _map_blocks(blocks: list[list[Clip]], rest: np.ndarray, cal, sole_y: float, jobs: int):
    """_retarget_block over the blocks, in order; jobs > 1 spreads them over worker processes (the
    results are the same: each block is computed alone, in one thread)."""
    if jobs <= 1:
        _init_worker(rest, cal, sole_y)
        yield from map(_retarget_block, blocks)
        return
    import multiprocessing as mp
    pool = mp.get_context("spawn").Pool(jobs, _init_worker, (rest, cal, sole_y))
    try:
        yield from pool.imap(_retarget_block, blocks, chunksize=4)
        pool.close()  # let the workers exit: their CPU time then counts in RUSAGE_CHILDREN
    finally:
        pool.terminate()
        pool.join()



def _slice(res: rt.Retargeted, a: int, b: int) -> rt.Retargeted:
    return rt.Retargeted(res.rotations[a:b], res.trans[a:b], res.positions[a:b], res.source[a:b], res.ground_shift)


def _windows(sequences: list[dict], labels: list[str], styles: list[str]) -> tuple[list[dict], list[dict]]:
    wins, singles = [], []
    for s in sequences:
        segs = [phases.Segment(x["start"], x["end"], x["label"]) for x in s["segments"]]
        for w in win.sequence_windows(segs, junctions={j["frame"] for j in s["junctions"]}):
            inside = [j for j in s["junctions"] if w.start < j["frame"] < w.start + w.length]
            wins.append({"seq": s["id"], "start": w.start, "len_p": w.len_p, "len_t": w.len_t, "len_c": w.len_c,
                         "label_p": w.label_p, "label_c": w.label_c, "boundary": w.boundary, "style": s["style"], "kind": w.kind,
                         "gap_root_cm": max([j["root_cm"] for j in inside], default=0.0),
                         "gap_pose_cm": max([j["pose_cm"] for j in inside], default=0.0),
                         "split": s["split"], "mirrored": s["mirrored"], "dataset": s["dataset"]})
        for x in segs:
            singles.append({"seq": s["id"], "start": x.start, "length": x.length, "label": x.label,
                            "style": s["style"], "split": s["split"], "mirrored": s["mirrored"],
                            "dataset": s["dataset"]})
    return wins, singles


def _dump(path: Path, obj) -> None:
    path.write_text(json.dumps(obj, indent=None, separators=(",", ":"), sort_keys=True) + "\n")


def joints_function(body):
    """frames (N, 315) -> joint positions (N, 52, 3) of the body (FK), for the splice match."""
    import torch

    from ..geometry.kinematics import forward_kinematics_frames
    rest = torch.as_tensor(body.rest_joints, dtype=torch.float64)

    def joints(frames: np.ndarray) -> np.ndarray:
        return forward_kinematics_frames(torch.from_numpy(np.asarray(frames, dtype=np.float64)), rest,
                                         list(body.parents))[1].numpy()
    return joints


def extras_only(out: Path, body_path: Path) -> dict:
    """Add continuation / synthetic windows to an existing corpus folder (export/data/extra_windows.py)."""
    from ..body.asset import load_body
    from .corpus_data import load_corpus
    c = load_corpus(out)
    return extra_windows.write(out, c.sequences, c.motion, joints_function(load_body(body_path)), c.labels, _log)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export corpus", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--body", type=Path, default=DEFAULT_BODY)
    ap.add_argument("--reports", type=Path, default=DEFAULT_REPORTS)
    ap.add_argument("--no-reports", action="store_true")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="worker processes for retargeting (default: min(2, CPUs)); the output does not depend on it")
    ap.add_argument("--extras-only", action="store_true",
                    help="only (re)write the continuation and synthetic windows of an existing corpus in --out")
    args = ap.parse_args(argv)
    if args.extras_only:
        print(json.dumps(extras_only(args.out, args.body)))
        return 0
    build(args.data, args.out, args.body, None if args.no_reports else args.reports, args.jobs)
    return 0
