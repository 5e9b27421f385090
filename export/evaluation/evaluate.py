"""The evaluation harness (DESIGN §7), like the paper, on the TEST split (real clips only).

    python -m export evaluate [--quick] [--corpus DIR] [--runs runs] [--out reports]

Writes reports/eval.json (every metric a [mean, low, high] triple over repetitions, 95% t-interval;
keys action.<method>.<metric>, transition.<method>.<metric>, long_term.<method>.<metric> = per-step
lists), reports/eval.md and reports/eval/*.png (export/evaluation/report.py).

Sections:
- action: S_c of real train/test windows (reference rows), MACVAE's S_c given the real S_p of test
  windows, ACTOR single-step: FID_train, FID_test, top1, top5, diversity, multimodality (+ foot height).
- transition: the transition frames only (FID), peak jerk and area under the jerk curve in the
  transition window, for real test windows, MACVAE (+ ablations) and ACTOR + interpolation (+ aligned).
- long_term: recurrent steps over random walks of TEST-split label pairs: per step recognizer top-1,
  transition FID, foot height and penetration; face-front vs zero canonicalization and the baselines.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch

from . import baselines, metrics
from .eval_data import FOOT_JOINTS, EvalData, Windows
from .long_term import long_term
from .report import checks
from .rollout import actor_step, macvae_step, style_ids
from .settings import INTERP_METHODS, MACVAE_METHODS, QUICK, Settings, capped, out_of_time

CHECKPOINT_NAMES = ("ckpt.pt", "last.pt", "model.pt", "best.pt")


class Recognize:
    """Recognizer logits/features of lists of world-frame motions (FK through EvalData)."""

    def __init__(self, recognizer, data: EvalData):
        self.model, self.data = recognizer, data
        self.max_len = recognizer.config.max_len
        if list(recognizer.config.labels) != list(data.labels):
            raise ValueError(f"evaluate: recognizer labels {recognizer.config.labels} differ from the corpus "
                             f"labels {data.labels}")

    def __call__(self, motions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        j, ln = self.data.joints(motions, self.max_len)
        return self.model.predict(j, ln)

    def with_foot(self, motions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, tuple[float, float]]:
        """(logits, features, (foot height, penetration)) with one forward kinematics pass."""
        j, ln = self.data.joints(motions)
        lg, ft = self.model.predict(j[:, :self.max_len], np.minimum(ln, self.max_len))
        return lg, ft, _foot_of(j, ln)


def generate_windows(name: str, model, actor, w: Windows, idx: np.ndarray, gen: torch.Generator,
                      batch: int = 256) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """[S_p, T, S_c] for the windows idx: MACVAE variants get the real S_p; the interpolation
    baselines generate S_p and S_c with ACTOR; 'actor' gives (None, None, S_c) single steps."""
    out = []
    for s in range(0, len(idx), batch):
        ii = idx[s:s + batch]
        if name in MACVAE_METHODS:
            prev = [w.part(i, "prev") for i in ii]
            t, c = macvae_step(model, prev, w.action[ii], w.trans_len[ii], w.curr_len[ii],
                               style_ids(model, w.style[ii]), gen)
            out += list(zip(prev, t, c))
        elif name in INTERP_METHODS:
            out += baselines.actor_interp(actor, w.prev_action[ii], w.action[ii], w.prev_len[ii], w.trans_len[ii],
                                          w.curr_len[ii], style_ids(actor, w.style[ii]), gen,
                                          aligned=name == "actor_interp_aligned")
        elif name == "actor":
            out += [(None, None, c) for c in actor_step(actor, w.action[ii], w.curr_len[ii],
                                                        style_ids(actor, w.style[ii]), gen)]
        else:
            raise ValueError(f"evaluate: unknown method {name!r}")
    return out


def _action_row(logits, feats, labels, ref_train, ref_test, rng, foot) -> dict[str, float]:
    k5 = min(5, logits.shape[1])
    return {"fid_train": metrics.fid(feats, ref_train), "fid_test": metrics.fid(feats, ref_test),
            "top1": metrics.topk_accuracy(logits, labels, 1), "top5": metrics.topk_accuracy(logits, labels, k5),
            "diversity": metrics.diversity(feats, rng), "multimodality": metrics.multimodality(feats, labels, rng),
            "foot_height": foot[0], "penetration": foot[1]}


def _foot_of(j: np.ndarray, ln: np.ndarray) -> tuple[float, float]:
    """Mean over motions of (foot height, penetration) of padded joints (N, T, 22, 3)."""
    hp = np.array([metrics.foot_height(j[i, :ln[i]], FOOT_JOINTS) for i in range(len(ln))])
    return float(hp[:, 0].mean()), float(hp[:, 1].mean())


def _foot(data: EvalData, motions: list[np.ndarray]) -> tuple[float, float]:
    return _foot_of(*data.joints(motions))


def _transition_stats(data: EvalData, rec: Recognize, triples, fps: float, context: int):
    """Transition features (N, F), per-sample (peak, area) jerk and jerk curves around the start."""
    full = [np.concatenate([p, t, c]) for p, t, c in triples]
    j, ln = data.joints(full)
    starts = np.array([len(p) for p, _, _ in triples])
    ends = starts + np.array([len(t) for _, t, _ in triples])
    jerk = np.array([metrics.transition_jerk(j[i, :ln[i]], int(starts[i]), int(ends[i]), fps)
                     for i in range(len(full))])
    trans_j = [j[i, starts[i]:ends[i]] for i in range(len(full))]
    tlen = ends - starts
    tj = np.zeros((len(full), int(tlen.max()), j.shape[2], 3), np.float32)
    for i, x in enumerate(trans_j):
        tj[i, :len(x)] = x
    _, feats = rec.model.predict(tj, tlen)
    curves = np.full((len(full), 2 * context + 20), np.nan)
    for i in range(len(full)):
        c = metrics.jerk_curve(j[i, :ln[i]], fps)  # entry e covers frames e..e+3, centred at e+1.5
        for k in range(curves.shape[1]):
            e = int(starts[i]) - context + k - 1
            if 0 <= e < len(c):
                curves[i, k] = c[e]
    return feats, jerk, curves


def _pair_counts(data: EvalData) -> list[list]:
    w = data.windows["test"]
    pairs: dict[tuple[int, int], int] = {}
    for a, b in zip(w.prev_action.tolist(), w.action.tolist()):
        pairs[(a, b)] = pairs.get((a, b), 0) + 1
    return [[data.labels[a], data.labels[b], n] for (a, b), n in sorted(pairs.items())]


def segment_section(data: EvalData, rec: Recognize, actor, settings: Settings, rng: np.random.Generator,
                    gen: torch.Generator, log=print) -> dict:
    """Supplement to the action section on all real single-action segments (many more than the test
    windows): real train / test segments and ACTOR generating each test segment's label and length.
    Keys action_segments.<method>.<metric>."""
    t0 = time.time()
    max_len = rec.max_len
    seg = {s: data.segments(s, mirrored=False, max_len=max_len) for s in ("train", "test")}
    real = {s: rec.model.predict(v.joints, v.lengths) for s, v in seg.items()}
    foot = {s: np.array([metrics.foot_height(v.joints[i, :v.lengths[i]], FOOT_JOINTS) for i in range(len(v.lengths))])
            for s, v in seg.items()}
    styles = data.segment_styles.get(("test", False), np.zeros(len(seg["test"].lengths), np.int64))
    per: dict[str, list[float]] = {}
    for r in range(settings.reps):
        tr, te = seg["train"].labels, seg["test"].labels
        gen_idx = capped(te, settings.cap_per_label, rng)
        ref_tr = capped(tr, settings.cap_per_label, rng)
        ref_te = capped(te, settings.cap_per_label, rng)
        real_tr = capped(tr, settings.cap_per_label, rng)
        f_tr, f_te = real["train"][1][ref_tr], real["test"][1][ref_te]
        rows = {"real_train": (real["train"][0][real_tr], real["train"][1][real_tr], tr[real_tr],
                               foot["train"][real_tr].mean(0)),
                "real_test": (real["test"][0][gen_idx], real["test"][1][gen_idx], te[gen_idx],
                              foot["test"][gen_idx].mean(0))}
        if actor is not None:
            motions = []
            for s in range(0, len(gen_idx), 256):
                ii = gen_idx[s:s + 256]
                motions += actor_step(actor, te[ii], seg["test"].lengths[ii], style_ids(actor, styles[ii]), gen)
            lg, ft, fh = rec.with_foot(motions)
            rows["actor"] = (lg, ft, te[gen_idx], np.array(fh))
        for name, (lg, ft, lab, fh) in rows.items():
            for k, v in _action_row(lg, ft, lab, f_tr, f_te, rng, fh).items():
                per.setdefault(f"action_segments.{name}.{k}", []).append(float(v))
    log(f"evaluate: segment supplement ({len(seg['test'].lengths)} test segments) in {time.time() - t0:.0f}s")
    return {k: metrics.mean_interval(v) for k, v in per.items()}


def run(data: EvalData, recognizer, models: dict, settings: Settings, log=print) -> dict:
    """All three sections. models: name -> model for 'actor' and the MACVAE variants present."""
    t0 = time.time()
    rng = np.random.default_rng(settings.seed)
    gen = torch.Generator().manual_seed(settings.seed)
    rec = Recognize(recognizer, data)
    fps = float(recognizer.config.fps)
    train_w, test_w = data.windows["train"], data.windows["test"]
    for name, model in models.items():
        if list(model.config.labels) != list(data.labels):
            raise ValueError(f"evaluate: {name} labels {list(model.config.labels)} differ from the corpus labels "
                             f"{list(data.labels)}")
    methods = [m for m in MACVAE_METHODS if m in models]
    actor = models.get("actor")
    if actor is not None:
        methods += ["actor", *INTERP_METHODS]
    log(f"evaluate: methods {methods}; windows train {len(train_w)} test {len(test_w)}")
    # real references, features computed once
    real = {}
    for split, w in (("train", train_w), ("test", test_w)):
        lg, ft = rec([w.part(i, "curr") for i in range(len(w))])
        has_t = w.trans_len > 0
        tf, tjerk, tcurves = _transition_stats(
            data, rec, [(w.part(i, "prev"), w.part(i, "trans"), w.part(i, "curr")) for i in np.flatnonzero(has_t)],
            fps, settings.jerk_context)
        real[split] = {"logits": lg, "feats": ft, "has_t": has_t, "t_feats": tf, "t_jerk": tjerk,
                       "t_curves": tcurves, "t_index": np.flatnonzero(has_t)}
    log(f"evaluate: real features in {time.time() - t0:.0f}s")
    per_rep: dict[str, list[float]] = {}

    def add(key: str, value: float) -> None:
        per_rep.setdefault(key, []).append(float(value))

    curves: dict[str, np.ndarray] = {"real_test": np.nanmean(real["test"]["t_curves"], 0)}
    t_sec = time.time()
    for r in range(settings.reps):
        tr = time.time()
        gen_idx = capped(test_w.action, settings.cap_per_label, rng)
        ref_tr = capped(train_w.action, settings.cap_per_label, rng)
        ref_te = capped(test_w.action, settings.cap_per_label, rng)
        real_tr_idx = capped(train_w.action, settings.cap_per_label, rng)
        ref_t_tr = capped(train_w.action, settings.cap_per_label, rng, train_w.trans_len > 0)
        ref_t_te = capped(test_w.action, settings.cap_per_label, rng, test_w.trans_len > 0)
        f_ref_tr, f_ref_te = real["train"]["feats"][ref_tr], real["test"]["feats"][ref_te]
        pos = {s: {int(k): n for n, k in enumerate(real[s]["t_index"])} for s in ("train", "test")}
        ft_ref_tr = real["train"]["t_feats"][[pos["train"][i] for i in ref_t_tr]]
        ft_ref_te = real["test"]["t_feats"][[pos["test"][i] for i in ref_t_te]]
        for name, w, idx, split in (("real_train", train_w, real_tr_idx, "train"), ("real_test", test_w, gen_idx, "test")):
            row = _action_row(real[split]["logits"][idx], real[split]["feats"][idx], w.action[idx], f_ref_tr, f_ref_te,
                              rng, _foot(data, [w.part(i, "curr") for i in idx]))
            for k, v in row.items():
                add(f"action.{name}.{k}", v)
        t_gen = np.array([i for i in gen_idx if test_w.trans_len[i] > 0], np.int64)
        rt = real["test"]
        sel = [pos["test"][i] for i in t_gen]
        add("transition.real_test.fid_train", metrics.fid(rt["t_feats"][sel], ft_ref_tr))
        add("transition.real_test.fid_test", metrics.fid(rt["t_feats"][sel], ft_ref_te))
        add("transition.real_test.peak_jerk", rt["t_jerk"][sel, 0].mean())
        add("transition.real_test.jerk_area", rt["t_jerk"][sel, 1].mean())
        for name in methods:
            out = generate_windows(name, models.get(name), actor, test_w, gen_idx, gen)
            sc = [c for _, _, c in out]
            lg, ft, fh = rec.with_foot(sc)
            row = _action_row(lg, ft, test_w.action[gen_idx], f_ref_tr, f_ref_te, rng, fh)
            if name in MACVAE_METHODS or name == "actor":
                for k, v in row.items():
                    add(f"action.{name}.{k}", v)
            if name == "actor":
                continue
            keep = [n for n, i in enumerate(gen_idx) if test_w.trans_len[i] > 0]
            tf, tjerk, tcurves = _transition_stats(data, rec, [out[n] for n in keep], fps, settings.jerk_context)
            add(f"transition.{name}.fid_train", metrics.fid(tf, ft_ref_tr))
            add(f"transition.{name}.fid_test", metrics.fid(tf, ft_ref_te))
            add(f"transition.{name}.peak_jerk", tjerk[:, 0].mean())
            add(f"transition.{name}.jerk_area", tjerk[:, 1].mean())
            if r == 0:
                curves[name] = np.nanmean(tcurves, 0)
        log(f"evaluate: repetition {r + 1}/{settings.reps} action+transition in {time.time() - tr:.0f}s")
        if out_of_time(settings, r, t_sec, 0.3, t0):
            log(f"evaluate: time budget: action+transition stop after {r + 1} repetitions")
            break
    reps_done = r + 1
    samples = {"action_generated": int(len(gen_idx)), "action_ref_train": int(len(ref_tr)),
               "action_ref_test": int(len(ref_te)), "transition_generated": int(len(t_gen)),
               "transition_ref_train": int(len(ref_t_tr)), "transition_ref_test": int(len(ref_t_te)),
               "long_term_sequences": settings.long_sequences}
    fdim = recognizer.config.feature_dim
    notes = [f"Each FID uses {v} {k.replace('_', ' ')} samples of {fdim}-d features: fewer than {fdim + 1} "
             "samples make the covariance singular, so that FID is unreliable."
             for k, v in samples.items() if v <= fdim]
    results = {k: metrics.mean_interval(v) for k, v in per_rep.items()}
    if data.segment_frames:
        results.update(segment_section(data, rec, actor, settings, rng, gen, log))
    results.update(long_term(data, rec, models, settings, rng, gen, real, log, run_start=t0))
    long_reps = results.pop("_long_reps", 0)
    results["meta"] = {"settings": asdict(settings),
                       "reps_done": {"action_transition": reps_done, "long_term": long_reps},
                       "labels": list(data.labels), "methods": methods, "samples": samples, "notes": notes,
                       "test_pairs": _pair_counts(data), "long_term_lengths": {
                           data.labels[k]: [int(a), int(b)] for k, (a, b) in enumerate(zip(*data.mean_lengths("test")))},
                       "windows": {"train": len(train_w), "test": len(test_w)}, "fps": fps,
                       "seconds": time.time() - t0, "source": data.source,
                       "jerk_curves": {k: [None if np.isnan(x) else float(x) for x in v] for k, v in curves.items()},
                       "jerk_curve_offset": -settings.jerk_context}
    results["checks"] = checks(results)
    return results


def find_checkpoint(folder: Path) -> Path | None:
    for n in CHECKPOINT_NAMES:
        if (folder / n).is_file():
            return folder / n
    pts = sorted(folder.glob("*.pt")) if folder.is_dir() else []
    return pts[-1] if pts else None


def main(argv: list[str] | None = None) -> None:
    from .eval_data import load_eval_data
    from .report import write_report
    from ..models import load_checkpoint
    from .recognizer import load_recognizer

    ap = argparse.ArgumentParser(prog="python -m export evaluate",
                                 description="Evaluate MultiAct Web models like the paper.")
    ap.add_argument("--quick", action="store_true", help="2 repetitions, few windows, 4 long-term steps")
    ap.add_argument("--corpus", default=None)
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--out", default="reports")
    ap.add_argument("--reps", type=int, default=None)
    ap.add_argument("--budget-minutes", type=float, default=None,
                    help="stop repeating a section (after 2 repetitions) when it would overrun its share")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    settings = QUICK if args.quick else Settings()
    if args.reps:
        settings.reps = args.reps
    if args.budget_minutes is not None:
        settings.budget_minutes = args.budget_minutes
    runs = Path(args.runs)
    recognizer, _ = load_recognizer(runs / "recognizer" / "recognizer.pt")
    models, used = {}, {}
    for name in ("actor", *MACVAE_METHODS):
        ck = find_checkpoint(runs / name)
        if ck is None:
            print(f"evaluate: no checkpoint under {runs / name}; {name} left out")
            continue
        models[name], _ = load_checkpoint(str(ck))
        used[name] = str(ck)
    data = load_eval_data(args.corpus)
    res = run(data, recognizer, models, settings)
    res["meta"]["checkpoints"] = used
    summary = runs / "recognizer" / "summary.json"
    if summary.is_file():
        res["meta"]["recognizer"] = json.loads(summary.read_text())
    out = Path(args.out)
    write_report(res, out)
    for c in res["checks"].values():
        print(("PASS" if c["pass"] else "FAIL" if c["pass"] is not None else "N/A "), c["text"], c["value"], c["threshold"])
