"""reports/corpus.json and reports/corpus.md from a built corpus cache.

    python -m export corpus-report [--corpus export/.cache/corpus] [--reports reports]

(`python -m export corpus` calls this at the end of a build, with the build's timings.)
"""

from __future__ import annotations

import argparse
import json
import platform
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from . import take_split
from ..paths import CORPUS, REPORTS

FPS = 20.0
GAP_BINS = [0, 0.25, 0.5, 1, 1.5, 2, 3, 4, 5, 7.5, 10, 20, 50, 100, 1e9]
LOCOMOTION_PREFIX = ("walk", "run", "dash")


def _load(p: Path, name: str):
    return json.loads((p / name).read_text())


def _pct(x, qs=(0, 10, 50, 90, 100)) -> dict:
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return {}
    return {f"p{q}": round(float(np.percentile(x, q)), 3) for q in qs} | {"mean": round(float(x.mean()), 3)}


def summarize(corpus: Path, timings: dict | None = None) -> dict:
    info = _load(corpus, "build_info.json")
    seqs = _load(corpus, "sequences.json")
    wins = _load(corpus, "windows.json")
    segs = _load(corpus, "segments.json")
    metrics = _load(corpus, "clip_metrics.json")
    juncs = _load(corpus, "junctions.json")
    labels = _load(corpus, "labels.json")
    real = [s for s in seqs if not s["mirrored"]]
    clip_split = {c: s["split"] for s in real for c in s["clips"]}
    clip_content = {c: s["content"] for s in real for c in s["clips"]}

    # retargeting
    mp = {k: m["mpjpe_cm"] for k, m in metrics.items()}
    by_content = defaultdict(list)
    for k, v in mp.items():
        by_content[clip_content.get(k, "?")].append(v)
    worst = sorted(metrics, key=lambda k: -metrics[k]["mpjpe_cm"])[:10]
    retarget = {
        "clips": len(metrics),
        "mpjpe_cm": _pct(list(mp.values())),
        "max_err_cm": _pct([m["max_err_cm"] for m in metrics.values()]),
        "mpjpe_uniform_cm": _pct([m.get("mpjpe_uniform_cm", float("nan")) for m in metrics.values()]),
        "max_err_uniform_cm": _pct([m.get("max_err_uniform_cm", float("nan")) for m in metrics.values()]),
        "worst_joint_counts": dict(Counter(m["worst_joint"] for m in metrics.values()).most_common()),
        "per_content_mean_mpjpe_cm": {k: round(float(np.mean(v)), 2) for k, v in sorted(by_content.items())},
        "worst_clips": [{"clip": k, **{kk: metrics[k][kk] for kk in ("mpjpe_cm", "max_err_cm", "worst_joint")}}
                        for k in worst],
        "worst_clips_uniform": [{"clip": k, "mpjpe_uniform_cm": metrics[k]["mpjpe_uniform_cm"],
                                 "max_err_uniform_cm": metrics[k]["max_err_uniform_cm"]}
                                for k in sorted(metrics, key=lambda k: -metrics[k].get("mpjpe_uniform_cm", 0.0))[:10]
                                if "mpjpe_uniform_cm" in metrics[k]],
        "foot_slide_cm_s": _pct([m["slide_cm_s"] for m in metrics.values()]),
        "foot_slide_source_cm_s": _pct([m.get("slide_source_cm_s", float("nan")) for m in metrics.values()]),
        "foot_slide_added_cm_s": _pct([m["slide_cm_s"] - m.get("slide_source_cm_s", float("nan")) for m in metrics.values()]),
        "penetration_cm": _pct([m["penetration_cm"] for m in metrics.values()]),
        "penetration_frames_frac": round(float(np.mean([m["penetration_frac"] for m in metrics.values()])), 4),
        "airborne_frames_frac": round(float(np.mean([m["airborne_frac"] for m in metrics.values()])), 4),
    }

    # continuity
    def hist(rows):
        g = [max(r["root_cm"], r["pose_cm"]) for r in rows]
        h = np.histogram(g, GAP_BINS)[0]
        return [{"from_cm": GAP_BINS[i], "to_cm": GAP_BINS[i + 1], "count": int(h[i])} for i in range(len(h))]
    gest = [j for j in juncs if not j["content"].startswith(LOCOMOTION_PREFIX)]
    loco = [j for j in juncs if j["content"].startswith(LOCOMOTION_PREFIX)]
    continuity = {
        "candidates": len(juncs), "continuous": sum(j["continuous"] for j in juncs),
        "joined": sum(j["joined"] for j in juncs),
        "threshold": {"root_cm": info["thresholds"]["join_root_cm"], "pose_cm": info["thresholds"]["join_pose_cm"]},
        "gesture": {"n": len(gest), "root_cm": _pct([j["root_cm"] for j in gest]),
                    "pose_cm": _pct([j["pose_cm"] for j in gest]),
                    "step_root_cm": _pct([j["step_root_cm"] for j in gest]),
                    "step_pose_cm": _pct([j["step_pose_cm"] for j in gest]),
                    "hist_max_gap": hist(gest), "continuous": sum(j["continuous"] for j in gest)},
        "locomotion": {"n": len(loco), "root_cm": _pct([j["root_cm"] for j in loco]),
                       "pose_cm": _pct([j["pose_cm"] for j in loco]),
                       "step_root_cm": _pct([j["step_root_cm"] for j in loco]),
                       "hist_max_gap": hist(loco), "continuous": sum(j["continuous"] for j in loco)},
    }

    # windows
    pairs = defaultdict(lambda: Counter())
    per_source = Counter()
    for w in wins:
        key = f"{w['label_p']} -> {w['label_c']}"
        pairs[key][("mirrored" if w["mirrored"] else "real") + "_" + w["split"]] += 1
        per_source[f"dataset-{w['dataset']}{' mirrored' if w['mirrored'] else ''}"] += 1
    windows = {
        "total": len(wins), "per_source": dict(sorted(per_source.items())),
        "per_pair": {k: dict(sorted(v.items())) for k, v in sorted(pairs.items())},
        "crossing_a_junction": sum(1 for w in wins if w["gap_root_cm"] > 0 or w["gap_pose_cm"] > 0),
        "length": _pct([w["len_p"] + w["len_t"] + w["len_c"] for w in wins]),
        "len_t": dict(Counter(w["len_t"] for w in wins).most_common()),
        "per_kind": dict(Counter(w.get("kind", "phase") for w in wins)),
    }
    pairs_seen = sorted({(w["label_p"], w["label_c"]) for w in wins if not w["mirrored"] and w["label_p"] != w["label_c"]})
    repeats_seen = sorted({w["label_p"] for w in wins if not w["mirrored"] and w["label_p"] == w["label_c"]})

    # splits: minutes (segments) and clip counts per label
    minutes = defaultdict(lambda: Counter())
    for s in segs:
        if not s["mirrored"]:
            minutes[s["label"]][s["split"]] += s["length"] / FPS / 60
    clips = defaultdict(lambda: Counter())
    for c, sp in clip_split.items():
        clips[clip_content[c]][sp] += 1
    splits = {
        "minutes_per_label": {k: {sp: round(v, 2) for sp, v in sorted(c.items())} for k, c in sorted(minutes.items())},
        "clips_per_content": {k: dict(sorted(c.items())) for k, c in sorted(clips.items())},
        "sequences": dict(Counter(s["split"] for s in real)),
        "leakage_check": _leakage(seqs),
        "by_take": take_split.split_summary(wins, seqs),
    }
    frames_real = sum(s["length"] for s in real)
    counts = {
        "archives": info["archives"], "labels": labels["labels"], "styles": labels["styles"],
        "sequences_real": len(real), "sequences_mirrored": len(seqs) - len(real),
        "frames_20fps_real": frames_real, "minutes_real": round(frames_real / FPS / 60, 2),
        "frames_total": info["frames"], "single_action_segments_real": sum(1 for s in segs if not s["mirrored"]),
        "stand_segments_real": sum(1 for s in segs if not s["mirrored"] and s["label"] == "stand"),
    }
    return {"counts": counts, "retarget": retarget, "continuity": continuity, "windows": windows,
            "pairs_seen_real": [list(p) for p in pairs_seen], "repeats_seen_real": repeats_seen, "splits": splits,
            "calibration": info["calibration"], "thresholds": info["thresholds"], "body": info["body"],
            "bone_lengths": info.get("bone_lengths"),
            "build": {"timings_s": timings or {}, "machine": f"{platform.machine()}, {_cpus()} CPU cores"},
            "license": info["license"], "attribution": info["attribution"]}


def _cpus() -> int:
    import os
    return os.cpu_count() or 0


def _leakage(seqs: list[dict]) -> dict:
    """Every source clip in exactly one split (mirrors included)."""
    where = defaultdict(set)
    for s in seqs:
        for c in s["clips"]:
            where[c].add(s["split"])
    bad = [c for c, v in where.items() if len(v) > 1]
    return {"clips": len(where), "clips_in_several_splits": len(bad)}


def _table(rows: list[list], head: list[str]) -> str:
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return "\n".join(out)


def to_markdown(r: dict) -> str:
    c, rt, co, w, sp = r["counts"], r["retarget"], r["continuity"], r["windows"], r["splits"]
    md = ["# Training corpus report (Bandai-Namco -> our body, 20 fps)", "",
          "Built by `python -m export corpus`; format in docs/corpus_format.md. Numbers below are measured by the "
          "build (this file is generated by export/data/corpus_report.py).", ""]
    md += ["## Counts", ""]
    rows = [[k, v["clips"], v["frames_30fps"], len(v["broken"]), len(v["label_mismatch"])] for k, v in c["archives"].items()]
    md += [_table(rows, ["archive", "clips read", "frames (30 fps)", "broken BVH", "label mismatches"]), ""]
    md += [f"- Sequences: {c['sequences_real']} real + {c['sequences_mirrored']} mirrored; "
           f"{c['frames_20fps_real']} real frames at 20 fps = {c['minutes_real']} min "
           f"(motion.npy holds {c['frames_total']} frames with the mirrors).",
           f"- Labels ({len(c['labels'])}): {', '.join(c['labels'])}.",
           f"- Styles ({len(c['styles'])}): {', '.join(c['styles'])}.",
           f"- Single-action segments (real): {c['single_action_segments_real']}, of which `stand`: "
           f"{c['stand_segments_real']}. Few rests: in dataset 2 a hand is up most of the time (the clips are cut "
           "around each repetition, and the still moments are holds with the hand raised, which do not count as "
           "rest), so `stand` comes mostly from the short pauses between repetitions and from dataset 1.", ""]
    md += ["## Retargeting", "",
           f"Per clip ({rt['clips']} clips), joint position error of our body (20 mapped joints) vs the source scaled to "
           "our proportions bone by bone (each source bone direction, our bone length, from the source's hip midpoint; "
           "the collars: our rest offset carried by the source's chest frame: `retarget.proportioned_source`), and, "
           "for comparison, vs the source scaled uniformly by leg length, "
           "which adds every difference in proportions between the two skeletons:", "",
           _table([["mean joint error (cm)"] + [rt["mpjpe_cm"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["max joint error (cm)"] + [rt["max_err_cm"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["mean error, uniform scaling (cm)"] + [rt["mpjpe_uniform_cm"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["max error, uniform scaling (cm)"] + [rt["max_err_uniform_cm"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["foot slide while planted, ours (cm/s)"] + [rt["foot_slide_cm_s"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["same measure on the source (cm/s)"] + [rt["foot_slide_source_cm_s"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["ours minus source (cm/s)"] + [rt["foot_slide_added_cm_s"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")],
                   ["deepest penetration (cm)"] + [rt["penetration_cm"].get(k) for k in ("p0", "p10", "p50", "p90", "p100", "mean")]],
                  ["per clip", "min", "p10", "median", "p90", "max", "mean"]), "",
           "Planted = a foot joint (ankle, ball) within 3 cm of its lowest level in the clip and slower than 0.5 m/s; "
           "sliding is its mean horizontal speed then.", "",
           f"Frames with a sole more than 1 cm below the ground: {rt['penetration_frames_frac']:.2%}; frames with both "
           f"feet more than 5 cm up (runs, jumps): {rt['airborne_frames_frac']:.2%}.", "",
           "Worst joint per clip: " + ", ".join(f"{k} {v}" for k, v in rt["worst_joint_counts"].items()) + ".", "",
           "Worst clips:", "",
           _table([[x["clip"], round(x["mpjpe_cm"], 2), round(x["max_err_cm"], 2), x["worst_joint"]] for x in rt["worst_clips"]],
                  ["clip", "mean (cm)", "max (cm)", "worst joint"]), "",
           "Worst clips against the uniformly scaled source: dataset-1 walks, dash and guide in the sad, "
           "not-confident and tired styles; their worst joints there are shoulders and wrists (the earlier build's "
           "report), the joints our 13 cm wider shoulders and 10 cm longer trunk move furthest:", "",
           _table([[x["clip"], round(x["mpjpe_uniform_cm"], 2), round(x["max_err_uniform_cm"], 2)]
                   for x in rt.get("worst_clips_uniform", [])], ["clip", "mean (cm)", "max (cm)"]), "",
           "Mean error per content: " + ", ".join(f"{k} {v}" for k, v in rt["per_content_mean_mpjpe_cm"].items()) + ".", ""]
    mean_err = rt["mpjpe_cm"].get("mean", float("nan"))
    bl = r.get("bone_lengths") or {}

    def diff(name: str) -> str:
        v = bl.get(name)
        return f"{abs(v['body'] - v['source']) * 100:.0f} cm {'more' if v['body'] > v['source'] else 'less'}" if v else "?"
    uni = rt["mpjpe_uniform_cm"].get("mean", float("nan"))
    md += [f"Target mean joint error under 3 cm over all clips (source in our proportions): "
           f"{'met' if mean_err < 3 else 'not met'} (mean {mean_err:.2f} cm; {uni:.2f} cm against the uniformly "
           f"scaled source). The uniform figure is dominated by where the two skeletons put their joints: compared with "
           f"the leg-scaled source, our neck -> head bone is {diff('neck -> head')}, the hip width {diff('hip width')}, "
           f"the shoulder width {diff('shoulder width')} and pelvis -> neck {diff('pelvis -> neck')} (table below). "
           "What stays in the proportion-matched figure is nearly constant over frames: at the branching pelvis a "
           "different joint placement also changes the angle between sibling bones (hips -> spine), our three spine "
           "joints stand for one source Chest, and twist is solved from hip / shoulder lines and bend planes rather "
           "than copied. The source's own Chest -> Shoulder direction (21 deg off its spine, ours 5 deg) is rig "
           "placement, which is why the collars are placed by the chest frame instead. "
           "export/tests/data/test_retarget.py checks both measures: equal proportions round-trip to 1e-6; limb bones "
           "scaled by random factors give no error against the proportioned source and over 1 cm against the "
           "uniformly scaled one.", ""]
    if r.get("bone_lengths"):
        md += ["Why the error is not smaller: bone directions are matched exactly, so the error is the difference in "
               "proportions and joint placement between the two skeletons (lengths in m, source scaled by leg length):", "",
               _table([[k, v["source"], v["body"]] for k, v in r["bone_lengths"].items()], ["bone", "source", "our body"]), ""]
    md += ["Limb twist axes calibrated on dataset 1 (axis in the source joint's frame, frames used, mean angle of the "
           "per-frame reference to it):", "",
           _table([[k, v["axis"], v["frames"], v["mean_spread_deg"]] for k, v in r["calibration"].items()],
                  ["joint", "axis", "frames", "spread (deg)"]), ""]
    md += ["## Continuity of consecutive clips (dataset 2)", "",
           f"{co['candidates']} candidate junctions (clip n -> n+1, same content and style); threshold: root gap <= "
           f"{co['threshold']['root_cm']} cm and pose gap <= {co['threshold']['pose_cm']} cm; "
           f"{co['continuous']} continuous, {co['joined']} joined (a block holds at most {r['thresholds']['block_clips']} clips).", ""]
    for name in ("gesture", "locomotion"):
        g = co[name]
        md += [f"**{name}** junctions: {g['n']}, continuous {g['continuous']}. Root gap (cm) {g['root_cm']}; pose gap (cm) "
               f"{g['pose_cm']}; ordinary frame step (last two frames of a clip, root, cm) {g['step_root_cm']}.", "",
               _table([[f"{b['from_cm']}-{b['to_cm']}", b["count"]] for b in g["hist_max_gap"]], ["max(root, pose) gap (cm)", "junctions"]), ""]
    md += ["Threshold: the gesture gaps have a mode at 0.5-1 cm and a second cluster at 5-20 cm (clips cut at different "
           "points); the histogram thins out between 3 and 5 cm, and 3 cm keeps the first mode and its tail. Locomotion "
           "junctions are never continuous (the turn-arounds were cut out). A joined seam is still larger than an "
           "ordinary frame step of a gesture at rest (median step 0.08 cm against a median continuous gap of about "
           "1 cm), a small pop inside the transition of a junction window. Every window stores the largest gap it "
           "crosses (`gap_root_cm`, `gap_pose_cm`), so a stricter cut is one filter away.", ""]
    md += ["## Windows [S_p, T, S_c]", "",
           f"Total {w['total']} (" + ", ".join(f"{k}: {v}" for k, v in w["per_source"].items()) + f"); crossing a junction: "
           f"{w['crossing_a_junction']}; by kind {w['per_kind']} (phase = a label change inside the motion, junction = the "
           f"seam to the next repetition in a joined take). Window length {w['length']}; transition lengths {w['len_t']}.", ""]
    keys = ["real_train", "real_val", "real_test", "mirrored_train", "mirrored_val", "mirrored_test"]
    md += [_table([[k] + [v.get(x, 0) for x in keys] for k, v in w["per_pair"].items()], ["pair"] + keys), ""]
    md += ["Label pairs with real transitions (in real, unmirrored clips): "
           + ", ".join(f"{a} -> {b}" for a, b in r["pairs_seen_real"]) + ". Repetitions of one action across a "
           "continuous junction: " + (", ".join(r["repeats_seen_real"]) or "none") + ". Every other pair has none in "
           "this data (in particular nothing between locomotion and standing, and nothing between two different "
           "gestures).", ""]
    md += ["## Splits", "",
           f"Sequences per split (real): {sp['sequences']}. Leakage check: {sp['leakage_check']}.", "",
           *(take_split.summary_markdown(sp["by_take"]) if "by_take" in sp else []),
           "Minutes per label (real clips; mirrored copies double them and follow their source's split):", "",
           _table([[k, v.get("train", 0), v.get("val", 0), v.get("test", 0)] for k, v in sp["minutes_per_label"].items()],
                  ["label", "train", "val", "test"]), "",
           "Clips per content:", "",
           _table([[k, v.get("train", 0), v.get("val", 0), v.get("test", 0)] for k, v in sp["clips_per_content"].items()],
                  ["content", "train", "val", "test"]), ""]
    b = r["build"]
    md += ["## Build", "", f"Body: {r['body']['name']} ({r['body']['file']}, sha256 {r['body']['sha256'][:16]}...). "
           f"Machine: {b['machine']}. Timings (s): {b['timings_s'] or 'not recorded'}.", ""]
    t = b["timings_s"] or {}
    if "build_s" in t:
        md += [f"Build time {t['build_s'] / 60:.1f} min wall ({t.get('jobs', 1)} retarget worker processes; CPU "
               f"{t.get('cpu_s', float('nan')) / 60:.1f} min over all processes; load average at the end "
               f"{t.get('load_average_end', '?')}): target under 20 min {'met' if t['build_s'] < 1200 else 'not met'}. "
               "Two builds give byte-identical files (export/tests/data/test_corpus_data.py builds the test corpus in one "
               "process and with two workers and compares every file).", ""]
    md += extra_markdown(r.get("extra_windows"))
    md += ["## Licence", "", "The motion is the Bandai-Namco Research Motion Dataset, CC BY-NC 4.0 (non-commercial, "
           "attribution). Anything trained on this corpus carries the same terms. Credit:", "", f"> {r['attribution']}", ""]
    return "\n".join(md)


def extra_summary(corpus: Path) -> dict | None:
    """Counts of the training-only windows (export/data/extra_windows.py), or None if the folder has none."""
    if not (corpus / "continuation.json").exists() or not (corpus / "synthetic.json").exists():
        return None
    from .extra_windows import counts
    cont, syn = _load(corpus, "continuation.json"), _load(corpus, "synthetic.json")
    out = counts(cont, syn)
    out["synthetic_match_cost_m2"] = _pct([r["match_cost"] for r in syn]) if syn else {}
    return out


def extra_markdown(e: dict | None) -> list[str]:
    if not e:
        return []
    from .extra_windows import CONTINUATION_PER_LABEL, MAX_JUNCTION_GAP_CM, SYNTHETIC_PER_PAIR
    from .splice import BLEND
    rows = [[lab, v.get("train", 0), v.get("val", 0)] for lab, v in e["continuation"].items()]
    md = ["## Training-only windows (issue #15: continuations and synthesized transitions)", "",
          "Written to continuation.json, synthetic.json and synthetic_motion.npy beside windows.json, which the "
          "evaluation reads; neither kind is ever evaluated (export/data/extra_windows.py). Junction windows whose "
          f"clip gap is above {MAX_JUNCTION_GAP_CM} cm (root or pose) are left out of training.", "",
          f"Continuation windows (a long single-label segment cut at seeded arbitrary frames, label_p = label_c; "
          f"about {CONTINUATION_PER_LABEL} per label where the segments allow; train and val sequences only):", "",
          _table(rows, ["label", "train", "val"]), "",
          f"Synthesized transitions (train only, flagged `synthetic`): pose-matched splices of two training segments "
          f"(feet, wrists, pelvis height and foot velocities matched in each frame's facing frame; facing and "
          f"position aligned; a {BLEND}-frame inertialization blend), {SYNTHETIC_PER_PAIR} per ordered label pair, "
          f"{e['synthetic_pairs']} pairs:", "",
          _table([[k, v] for k, v in e["synthetic"].items()], ["kind", "windows"]), ""]
    if e.get("synthetic_match_cost_m2"):
        md += [f"Match cost (squared feature distance at the cut, m^2) percentiles: {e['synthetic_match_cost_m2']}.", ""]
    return md


def write_reports(corpus: Path, reports: Path, timings: dict | None = None) -> dict:
    reports.mkdir(parents=True, exist_ok=True)
    if timings is None and (reports / "corpus.json").exists():
        timings = json.loads((reports / "corpus.json").read_text()).get("build", {}).get("timings_s")
    r = summarize(corpus, timings)
    r["extra_windows"] = extra_summary(corpus)
    (reports / "corpus.json").write_text(json.dumps(r, indent=1, sort_keys=True) + "\n")
    (reports / "corpus.md").write_text(to_markdown(r))
    return r


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m export corpus-report", description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=CORPUS)
    ap.add_argument("--reports", type=Path, default=REPORTS)
    args = ap.parse_args(argv)
    write_reports(args.corpus, args.reports)
    print(args.reports / "corpus.md")
    return 0
