"""The boundary section of the evaluation (issue #14): every method continues the REAL S_p of each
distinct test boundary with the boundary's real next label and lengths; seams, smoothness, transition
and action FID against the other half of the real boundaries, and action top-1.

Per repetition: one random crop per distinct test boundary; the boundaries split into disjoint halves
A and B (fid_protocol.halves). Generated motion continues A; its FIDs are against real B; the floors are
real A vs real B. Keys (values are per repetition, collected into triples):
- seam.<m>.{jump_cm, jump_max_cm_median, jump_max_cm_p90, velocity_mismatch, speed_after, freeze_ratio,
  jump_real_matched, jump_ratio, velocity_mismatch_real_matched, speed_after_real_matched}, m also real_test;
- transition.<m>.{peak_jerk, auj, peak_at_seam (share of samples whose peak jerk is on a stencil across
  the seam), fid, fid_train} and transition.{real_test, real_in_clip,
  real_junction}.{peak_jerk, auj};
- action.<m>.{fid, fid_train, top1, top1_seen_v1, top1_unseen_v1}, action.real_test.{top1, same_label_share};
- the same for macvae_z0 (MACVAE with zero noise) and two constructed controls (control_triples): a
  random real train transition that ignores S_p, and the exact slerp between the true frames;
- fid_floor.transition, fid_floor.action.
The transition clip scored by the recognizer is T, extended into S_c to at least MIN_CLIP frames (the
recognizer is trained on crops of 5+ frames).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from . import baselines, metrics, seams, smoothness
from .collect import Collector
from .methods import ZERO_NOISE, Generators, generate
from .fid_protocol import halves
from .settings import out_of_time as settings_out_of_time

MIN_CLIP = 5


@dataclass
class Context:
    """What every section needs."""
    data: object  # EvalData
    rec: object  # recognize.Recognize
    gens: Generators
    ref: object  # eval_reference.RealReference
    fps: float
    rng: np.random.Generator
    gen: torch.Generator
    reps: int
    log: object = print
    budget_s: float = 0.0  # > 0: stop repeating (after 2) when a further repetition would pass it
    started: float = 0.0
    trained_next: list | None = None  # labels that are S_c of some MACVAE training window (None: unknown)


def transition_clip(p: np.ndarray, t: np.ndarray, c: np.ndarray) -> np.ndarray:
    """T, extended with S_c's first frames to at least MIN_CLIP frames."""
    return np.concatenate([t, c[:max(0, MIN_CLIP - len(t))]])


def out_of_time(ctx: Context, r: int, t_section: float, share: float) -> bool:
    """After >= 2 repetitions: would one more end after ctx.started + share * budget? (settings.out_of_time)"""
    return settings_out_of_time(ctx.budget_s, ctx.started, r, t_section, share)


def _motion_stats(ctx: Context, triples) -> tuple[dict, np.ndarray]:
    """Seam table and jerk curves (N, WINDOW) of [S_p, T, S_c] triples."""
    full = [np.concatenate(x) for x in triples]
    j, ln = ctx.data.joints(full)
    seam_at = [len(p) for p, _, _ in triples]
    table = seams.seam_table([j[i, :ln[i]] for i in range(len(full))], seam_at, ctx.fps)
    curves = np.stack([smoothness.seam_curve(j[i, :ln[i]], s, ctx.fps) for i, s in enumerate(seam_at)])
    return table, curves


def _add_motion(col: Collector, ctx: Context, name: str, table: dict, curves: np.ndarray) -> None:
    for k, v in seams.summarize(table, ctx.ref.seam).items():
        col.add(f"seam.{name}.{k}", v)
    # share of samples whose largest jerk entry is one of the stencils spanning the seam (s-3..s, s-2..s+1, s-1..s+2)
    peak = np.nanargmax(np.where(np.isfinite(curves), curves, -np.inf), axis=1)
    col.add(f"transition.{name}.peak_at_seam", float(np.mean(peak < smoothness.BEFORE)))
    pj, auj = smoothness.peak_and_auj(curves, ctx.ref.jerk_mean, ctx.fps)
    col.add(f"transition.{name}.peak_jerk", pj)
    col.add(f"transition.{name}.auj", auj)


def control_triples(name: str, triples: list, train_triples: list, rng: np.random.Generator) -> list:
    """Constructed cases that show what the transition FID cannot see and the seam metrics can:
    'control_random_train': a random real TRAIN transition and action, placed on S_p's last frame
    (baselines.align_to) - real motion that ignores the past pose; 'control_true_slerp': the slerp
    between S_p's last frame and the real S_c's first, then the real S_c."""
    out = []
    for p, t, c in triples:
        if name == "control_true_slerp":
            out.append((p, baselines.interpolate(p[-1], c[0], len(t)), c))
        elif name == "control_random_train":
            _, t2, c2 = train_triples[int(rng.integers(len(train_triples)))]
            placed = baselines.align_to(p[-1], np.concatenate([t2, c2]))
            out.append((p, placed[:len(t2)], placed[len(t2):]))
        else:
            raise ValueError(f"boundaries.control_triples: unknown control {name!r}")
    return out


CONTROLS = ("control_random_train", "control_true_slerp")


def boundary_section(ctx: Context, methods: list[str], col: Collector, share: float) -> dict:
    """Fill `col` (module docstring); returns meta (sample sizes, mean jerk curves of repetition 1)."""
    w, tw = ctx.data.windows["test"], ctx.data.windows["train"]
    t0 = time.time()
    triples = [(w.part(i, "prev"), w.part(i, "trans"), w.part(i, "curr")) for i in range(len(w))]
    lg_c, ft_c = ctx.rec([c for _, _, c in triples])
    _, ft_t = ctx.rec([transition_clip(*x) for x in triples])
    tr_idx = tw.one_per_boundary(np.random.default_rng(0))
    _, ft_train_c = ctx.rec([tw.part(i, "curr") for i in tr_idx])
    _, ft_train_t = ctx.rec([transition_clip(tw.part(i, "prev"), tw.part(i, "trans"), tw.part(i, "curr"))
                             for i in tr_idx])
    train_triples = [(tw.part(i, "prev"), tw.part(i, "trans"), tw.part(i, "curr")) for i in tr_idx]
    ctx.log(f"evaluate: boundary section: real features of {len(w)} test / {len(tr_idx)} train windows "
            f"in {time.time() - t0:.0f}s")
    one = w.one_per_boundary(np.random.default_rng(0))
    meta: dict = {"curves": {}, "feature_trace": {  # spread of real test features, one per boundary
        "transition": float(np.trace(np.cov(ft_t[one], rowvar=False))),
        "action": float(np.trace(np.cov(ft_c[one], rowvar=False)))}}
    t_sec = time.time()
    for r in range(ctx.reps):
        tr = time.time()
        idx = w.one_per_boundary(ctx.rng)
        ha, hb = halves(len(idx), ctx.rng)
        a, b = idx[ha], idx[hb]
        col.add("fid_floor.transition", metrics.fid(ft_t[a], ft_t[b]))
        col.add("fid_floor.action", metrics.fid(ft_c[a], ft_c[b]))
        col.add("fid_floor_train.transition", metrics.fid(ft_t[a], ft_train_t))
        col.add("fid_floor_train.action", metrics.fid(ft_c[a], ft_train_c))
        col.add("action.real_test.top1", metrics.topk_accuracy(lg_c[a], w.action[a], 1))
        same = w.prev_action[a] == w.action[a]
        col.add("action.real_test.same_label_share", float(same.mean()))
        table, curves = _motion_stats(ctx, [triples[i] for i in a])
        _add_motion(col, ctx, "real_test", table, curves)
        ref_curves = {"real_in_clip": ctx.ref.in_clip_curves(len(a), ctx.rng)}
        jc = ctx.ref.junction_curves()
        if len(jc):
            ref_curves["real_junction"] = jc[ctx.rng.choice(len(jc), size=len(jc))]  # bootstrap over repetitions
        for name, c in ref_curves.items():
            pj, auj = smoothness.peak_and_auj(c, ctx.ref.jerk_mean, ctx.fps)
            col.add(f"transition.{name}.peak_jerk", pj)
            col.add(f"transition.{name}.auj", auj)
        if r == 0:
            meta["curves"]["real_test"] = np.nanmean(curves, 0).tolist()
            meta["curves"].update({k: np.nanmean(v, 0).tolist() for k, v in ref_curves.items()})
        seen = w.seen_v1[a]
        extra = [ZERO_NOISE] if "macvae" in ctx.gens.models else []
        for m in list(methods) + extra + list(CONTROLS):
            if m in CONTROLS:
                out = control_triples(m, [triples[i] for i in a], train_triples, ctx.rng)
            else:
                out = generate(m, ctx.gens, [triples[i][0] for i in a], w.action[a], w.trans_len[a], w.curr_len[a],
                               w.style[a], ctx.gen)
            table, curves = _motion_stats(ctx, out)
            _add_motion(col, ctx, m, table, curves)
            for mask, tag in ((seen, "seen_v1"), (~seen, "unseen_v1")):  # boundaries block-split models trained on
                if mask.any():
                    col.add(f"seam.{m}.jump_cm_{tag}", float(table["jump_cm"][mask].mean()))
            lg, ft = ctx.rec([c for _, _, c in out])
            _, ftt = ctx.rec([transition_clip(*x) for x in out])
            col.add(f"action.{m}.fid", metrics.fid(ft, ft_c[b]))
            col.add(f"action.{m}.fid_train", metrics.fid(ft, ft_train_c))
            hit = lg.argmax(1) == w.action[a]
            col.add(f"action.{m}.top1", float(hit.mean()))
            for mask, tag in ((seen, "seen_v1"), (~seen, "unseen_v1")):
                if mask.any():
                    col.add(f"action.{m}.top1_{tag}", float(hit[mask].mean()))
            col.add(f"transition.{m}.fid", metrics.fid(ftt, ft_t[b]))
            col.add(f"transition.{m}.fid_train", metrics.fid(ftt, ft_train_t))
            if r == 0:
                meta["curves"][m] = np.nanmean(curves, 0).tolist()
        ctx.log(f"evaluate: boundary repetition {r + 1}/{ctx.reps} ({len(a)} generated, {len(b)} reference "
                f"boundaries, {len(methods)} methods) in {time.time() - tr:.0f}s")
        if out_of_time(ctx, r, t_sec, share):
            ctx.log(f"evaluate: time budget: boundary section stops after {r + 1} repetitions")
            break
    seen = np.array([w.seen_v1[w.boundary == k].any() for k in np.unique(w.boundary)], bool)
    meta.update(short_transition_share=float(np.mean(w.trans_len[one] < seams.AFTER + 1)), reps=r + 1,
                boundaries=int(len(np.unique(w.boundary))), windows=len(w), half_generated=int(len(a)),
                half_reference=int(len(b)), train_boundaries=int(len(tr_idx)),
                seen_v1_share=float(seen.mean()) if len(seen) else None)
    return meta
