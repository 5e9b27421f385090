"""Label fidelity (issue #14): does the output perform the label that was asked for, where it differs
from the previous one?

Label change: per repetition, every distinct test boundary's real S_p gets a requested label drawn
uniformly from the labels OTHER than its previous label (all labels, not only the pairs seen in the
test split), with that label's default transition / action lengths. Recognizer top-1 of the generated
S_c against the requested label: `label_change.<m>.top1`, and per boundary category of (previous,
requested) (take_split.category): `label_change.<m>.<category>.top1`; per requested label:
`per_label.<m>.<label>.top1` and `per_label.<m>.<category>.<label>.top1`; restricted to the labels the
recognizer recognizes on real test segments (top-1 >= RECOGNIZABLE): `label_change.<m>.top1_recognizable`;
to the labels that are S_c of some MACVAE training window: `label_change.<m>.top1_trained_labels`.
Reference rows: `per_label.real_test.<label>.top1` (real test segments, cropped to the recognizer's
max_len) and `per_label.actor.<label>.top1` (ACTOR's first step: PER_LABEL samples of every label).
"""

from __future__ import annotations

import time

import numpy as np

from . import metrics
from .boundaries import Context, out_of_time
from .collect import Collector
from .methods import generate
from .rollout import actor_step
from ..data.take_split import category

PER_LABEL = 16  # ACTOR first-step samples per label and repetition
RECOGNIZABLE = 0.8  # real test per-label top-1 at which a label counts as recognizable


def requested_labels(prev: np.ndarray, n_labels: int, rng: np.random.Generator) -> np.ndarray:
    """(N,) labels drawn uniformly from range(n_labels) minus each prev label."""
    prev = np.asarray(prev, np.int64)
    if n_labels < 2:
        raise ValueError(f"eval_labels.requested_labels: need at least 2 labels, got {n_labels}")
    draw = rng.integers(0, n_labels - 1, size=prev.shape)  # skip prev: values >= prev shift up by one
    return draw + (draw >= prev)


def _by_group(col: Collector, prefix: str, hit: np.ndarray, groups: list[str]) -> None:
    for g in sorted(set(groups)):
        sel = np.array([x == g for x in groups])
        col.add(f"{prefix}.{g}.top1", float(hit[sel].mean()))


def label_section(ctx: Context, methods: list[str], lengths: tuple[np.ndarray, np.ndarray], col: Collector,
                  share: float) -> dict:
    w, labels = ctx.data.windows["test"], ctx.data.labels
    tl, al = lengths
    seg = ctx.data.segments("test", mirrored=False, max_len=ctx.rec.max_len)
    lg, _ = ctx.rec.model.predict(seg.joints, seg.lengths)
    hit = lg.argmax(1) == seg.labels
    # labels the recognizer itself gets right on real test segments (>= RECOGNIZABLE): where a miss is the generator's
    known = {int(k) for k in np.unique(seg.labels) if hit[seg.labels == k].mean() >= RECOGNIZABLE}
    trained = {labels.index(x) for x in ctx.trained_next} if ctx.trained_next is not None else None
    t_sec = time.time()
    cats: dict[str, int] = {}
    for r in range(ctx.reps):
        tr = time.time()
        for k in np.unique(seg.labels):  # a bootstrap of the real segments per repetition
            sel = np.flatnonzero(seg.labels == k)
            col.add(f"per_label.real_test.{labels[k]}.top1", float(hit[ctx.rng.choice(sel, size=len(sel))].mean()))
        idx = w.one_per_boundary(ctx.rng)
        req = requested_labels(w.prev_action[idx], len(labels), ctx.rng)
        cat = [category(labels[a], labels[b]) for a, b in zip(w.prev_action[idx], req)]
        for c in cat:
            cats[c] = cats.get(c, 0) + 1
        prev = [w.part(i, "prev") for i in idx]
        for m in methods:
            out = generate(m, ctx.gens, prev, req, tl[req], al[req], w.style[idx], ctx.gen)
            lgm, _ = ctx.rec([c for _, _, c in out])
            ok = lgm.argmax(1) == req
            col.add(f"label_change.{m}.top1", float(ok.mean()))
            rk = np.isin(req, list(known))
            if rk.any():
                col.add(f"label_change.{m}.top1_recognizable", float(ok[rk].mean()))
            if trained is not None and np.isin(req, list(trained)).any():
                tr_mask = np.isin(req, list(trained))
                col.add(f"label_change.{m}.top1_trained_labels", float(ok[tr_mask].mean()))
                col.add("label_change.requests.trained_label_share", float(tr_mask.mean()))
            _by_group(col, f"label_change.{m}", ok, cat)
            _by_group(col, f"per_label.{m}", ok, [labels[k] for k in req])
            for c in set(cat):
                s = np.array([x == c for x in cat])
                _by_group(col, f"per_label.{m}.{c}", ok[s], [labels[k] for k in req[s]])
        actor = ctx.gens.models.get("actor")
        if actor is not None:
            lab = np.repeat(np.arange(len(labels)), PER_LABEL)
            style = ctx.rng.choice(w.style, size=len(lab))
            motions = actor_step(actor, lab, al[lab], style if getattr(actor.config, "use_style", False)
                                 else np.zeros_like(style), ctx.gen)
            lga, _ = ctx.rec(motions)
            _by_group(col, "per_label.actor", lga.argmax(1) == lab, [labels[k] for k in lab])
        ctx.log(f"evaluate: label-change repetition {r + 1}/{ctx.reps} ({len(idx)} requests) in {time.time() - tr:.0f}s")
        if out_of_time(ctx, r, t_sec, share):
            ctx.log(f"evaluate: time budget: label-change section stops after {r + 1} repetitions")
            break
    return {"reps": r + 1, "requests_per_rep": int(len(idx)), "category_requests": cats,
            "real_test_segments": int(len(seg.labels))}
