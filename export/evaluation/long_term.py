"""The long-term section of the evaluation (issue #14): 20 recurrent steps whose label changes at every
step, drawn over ALL labels (not only the pairs of the test split).

Methods: MACVAE (+ ablations present), from ACTOR's first step (rollout.multiact); ACTOR +
interpolation, every step placed on the previous (baselines.interp_rollout, aligned); ACTOR +
inertialization (every step's ACTOR motion inertialized from the previous step); `<m>+finish` for a
registered post-process (applied to the whole long motion, step starts and transition lengths given).
Per step k (lists of `steps` triples):
- long_term.<m>.top1: recognizer top-1 of step k's action against its label;
- long_term.<m>.foot_height / .penetration: lowest foot joint above / below z = 0 over the step's frames
  (transition + action), m;
- long_term.<m>.skate / .skate_ratio: foot skate of the step's frames (foot_metrics, m/s) and its ratio
  to the real test skate;
- long_term.<m>.jump_cm: the seam jump into the step (none for step 1); .jump_real_matched: real in-clip
  motion's jump at the same speed before the seam (seams.InClipReference, as the boundary section's);
  .jump_ratio: their ratio (a seam after fast motion, e.g. ACTOR's walking first step, is expected to move
  more than one after a pose).
Per category of (previous label, label) over steps 2..: long_term_category.<m>.<category>.top1.
Reference: long_term.real_test.{foot_height, penetration, skate} (real test sequences).
Repeated label (MACVAE variants): long_term_repeat.<m>.foot_height per step, every sequence one label
(drawn from those MACVAE was trained to produce) at all steps: the protocol of the first evaluation,
whose test pairs were mostly repetitions; it shows how the sinking depends on what is asked.
"""

from __future__ import annotations

import time

import numpy as np

from . import baselines, foot_metrics, seams
from . import inertialize as inert
from .boundaries import Context, out_of_time
from .collect import Collector
from .methods import FINISH, MACVAE_METHODS
from .rollout import LongMotion, StepSpan, actor_step, multiact
from ..data.take_split import category

LONG_TERM_BASES = MACVAE_METHODS + ("actor_interp", "inertialized")


def change_every_step(n: int, steps: int, n_labels: int, rng: np.random.Generator) -> np.ndarray:
    """(n, steps) label ids, uniform over all labels, each differing from the step before."""
    if n_labels < 2:
        raise ValueError(f"eval_long_term.change_every_step: need at least 2 labels, got {n_labels}")
    out = np.zeros((n, steps), np.int64)
    out[:, 0] = rng.integers(0, n_labels, size=n)
    for k in range(1, steps):
        d = rng.integers(0, n_labels - 1, size=n)
        out[:, k] = d + (d >= out[:, k - 1])
    return out


def inertial_rollout(actor, labels: np.ndarray, trans_len: np.ndarray, action_len: np.ndarray, gen, style) -> list[LongMotion]:
    """ACTOR's step k (one frame longer than transition + action), placed on the previous step's last
    frame and inertialized from it (inertialize.py)."""
    b, s = labels.shape
    first = actor_step(actor, labels[:, 0], action_len[labels[:, 0]], style, gen)
    parts = [[f] for f in first]
    spans = [[StepSpan(int(labels[i, 0]), 0, 0, len(first[i]))] for i in range(b)]
    last = first
    for k in range(1, s):
        lab = labels[:, k]
        nxt = actor_step(actor, lab, trans_len[lab] + action_len[lab] + 1, style, gen)
        new_last = []
        for i in range(b):
            lt = int(trans_len[lab[i]])
            out = inert.inertialize(last[i], baselines.align_to(last[i][-1], nxt[i]), lt)
            start = spans[i][-1].end
            parts[i].append(out)
            spans[i].append(StepSpan(int(lab[i]), start, start + lt, start + len(out)))
            new_last.append(out[lt:])
        last = new_last
    return [LongMotion(np.concatenate(p).astype(np.float32), sp) for p, sp in zip(parts, spans)]


def _rollout(ctx: Context, name: str, labels, tl, al, style) -> list[LongMotion]:
    base = name[:-len(FINISH)] if name.endswith(FINISH) else name
    models, actor = ctx.gens.models, ctx.gens.models["actor"]
    st = style if getattr(actor.config, "use_style", False) else np.zeros_like(style)
    if base in MACVAE_METHODS:
        seqs = multiact(actor, models[base], labels, tl, al, ctx.gen, style=st)
    elif base == "actor_interp":
        seqs = baselines.interp_rollout(actor, labels, tl, al, ctx.gen, aligned=True, style=st)
    elif base == "inertialized":
        seqs = inertial_rollout(actor, labels, tl, al, ctx.gen, st)
    else:
        raise ValueError(f"eval_long_term: unknown long-term method {name!r}")
    if name != base:
        fn = ctx.gens.post[name]
        for m in seqs:
            out = np.asarray(fn(m.frames, [s.trans_start for s in m.steps],
                                [s.action_start - s.trans_start for s in m.steps],
                                ctx.gens.rest_joints, ctx.gens.parents, dict(ctx.gens.post_options)))
            if out.shape != m.frames.shape:
                raise ValueError(f"eval_long_term: post-process of {name} returned {out.shape}, expected {m.frames.shape}")
            m.frames = out.astype(np.float32)
    return seqs


def long_term_methods(methods: list[str]) -> list[str]:
    return [m for m in methods if (m[:-len(FINISH)] if m.endswith(FINISH) else m) in LONG_TERM_BASES]


def long_term_section(ctx: Context, methods: list[str], lengths, col: Collector, steps: int, sequences: int,
                      share: float) -> dict:
    if "actor" not in ctx.gens.models:
        return {"reps": 0}
    tl, al = lengths
    labels_all = ctx.data.labels
    for k, v in (("foot_height", ctx.ref.foot_height), ("penetration", ctx.ref.penetration), ("skate", ctx.ref.skate)):
        col.add(f"long_term.real_test.{k}", v)
    t_sec = time.time()
    for r in range(ctx.reps):
        tr = time.time()
        labels = change_every_step(sequences, steps, len(labels_all), ctx.rng)
        style = ctx.rng.choice(ctx.data.windows["test"].style, size=sequences)
        for name in long_term_methods(methods):
            seqs = _rollout(ctx, name, labels, tl, al, style)
            j, ln = ctx.data.joints([m.frames for m in seqs])
            hits: dict[str, list[bool]] = {}
            for k in range(steps):
                acts = [m.action(k) for m in seqs]
                lg, _ = ctx.rec(acts)
                ok = lg.argmax(1) == labels[:, k]
                col.add_steps(f"long_term.{name}.top1", k, float(ok.mean()), steps)
                spans = [m.steps[k] for m in seqs]
                step_j = [j[i, s.trans_start:s.end] for i, s in enumerate(spans)]
                hp = np.array([foot_metrics.height_and_penetration(x) for x in step_j])
                col.add_steps(f"long_term.{name}.foot_height", k, float(hp[:, 0].mean()), steps)
                col.add_steps(f"long_term.{name}.penetration", k, float(hp[:, 1].mean()), steps)
                sk = foot_metrics.skate_of(step_j, ctx.fps)
                col.add_steps(f"long_term.{name}.skate", k, sk, steps)
                col.add_steps(f"long_term.{name}.skate_ratio", k, sk / ctx.ref.skate if ctx.ref.skate > 0 else np.nan, steps)
                if k > 0:
                    tab = seams.seam_table([j[i, :ln[i]] for i in range(len(seqs))], [s.trans_start for s in spans], ctx.fps)
                    jump = float(tab["jump_cm"].mean())
                    col.add_steps(f"long_term.{name}.jump_cm", k, jump, steps)
                    real = float(np.nanmean(ctx.ref.seam.expected("jump_cm", tab["speed_before"])))
                    col.add_steps(f"long_term.{name}.jump_real_matched", k, real, steps)
                    col.add_steps(f"long_term.{name}.jump_ratio", k, jump / real if real > 0 else np.nan, steps)
                    for i, o in enumerate(ok):
                        hits.setdefault(category(labels_all[labels[i, k - 1]], labels_all[labels[i, k]]), []).append(bool(o))
            for c, v in hits.items():
                col.add(f"long_term_category.{name}.{c}.top1", float(np.mean(v)))
        if ctx.trained_next:  # the same label at every step (what the test pairs mostly are): how far the feet sink
            pool = [labels_all.index(x) for x in ctx.trained_next]
            rep_labels = np.repeat(ctx.rng.choice(pool, size=(sequences, 1)), steps, axis=1)
            for name in [m for m in methods if m in MACVAE_METHODS]:
                seqs = _rollout(ctx, name, rep_labels, tl, al, style)
                j, _ = ctx.data.joints([m.frames for m in seqs])
                for k in range(steps):
                    h = [foot_metrics.height_and_penetration(j[i, m.steps[k].trans_start:m.steps[k].end])[0]
                         for i, m in enumerate(seqs)]
                    col.add_steps(f"long_term_repeat.{name}.foot_height", k, float(np.mean(h)), steps)
        ctx.log(f"evaluate: long-term repetition {r + 1}/{ctx.reps} ({sequences} x {steps} steps) in {time.time() - tr:.0f}s")
        if out_of_time(ctx, r, t_sec, share):
            ctx.log(f"evaluate: time budget: long-term stops after {r + 1} repetitions")
            break
    return {"reps": r + 1, "sequences": sequences, "steps": steps}
