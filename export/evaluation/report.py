"""reports/eval.json, reports/eval.md and reports/eval/*.png from the results of export/evaluation/evaluate.py.

The markdown states each paper claim as measured here: "holds", "does NOT hold" or "within noise",
with its figures, and every FID beside the real-vs-real floor of the same sample size.
    python -m export eval-report [reports]     # rewrite eval.md and the plots from eval.json
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .fid_protocol import difference_verdict, small_sample_note, verdict  # noqa: E402
from ..data.take_split import CATEGORIES  # noqa: E402
from .boundaries import CONTROLS  # noqa: E402

SEAM_COLS = ("jump_cm", "jump_real_matched", "jump_max_cm_median", "jump_max_cm_p90", "velocity_mismatch",
             "velocity_mismatch_real_matched", "speed_after", "freeze_ratio")
LONG_COLS = ("top1", "foot_height", "penetration", "skate_ratio", "jump_cm", "jump_real_matched", "jump_ratio")


def _fmt(t, digits=3) -> str:
    if t is None:
        return "n/a"
    m, lo, hi = t
    return f"{m:.{digits}f} ± {(hi - lo) / 2:.{digits}f}"


def _m(res, key, step=None):
    v = res.get(key)
    if v is not None and step is not None:
        v = v[step] if step < len(v) else None
    return None if v is None else v[0]


def _n(x, d=3) -> str:
    return "n/a" if x is None else f"{x:.{d}f}"


def _rows(res: dict, methods: list[str], section: str, cols) -> list[str]:
    out = ["| method | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for r in methods:
        if any(f"{section}.{r}.{c}" in res for c in cols):
            out.append(f"| {r} | " + " | ".join(_fmt(res.get(f"{section}.{r}.{c}")) for c in cols) + " |")
    return out


def _claim(text: str, verdict_: str, figures: str) -> str:
    return f"- {text}: **{verdict_}** ({figures})"


def claims(res: dict) -> list[str]:
    """The paper's claims and ours, each 'holds', 'does NOT hold', 'within noise' or 'n/a'."""
    out = []
    floor = res.get("fid_floor.transition")
    m, a = res.get("transition.macvae.fid"), res.get("transition.actor_interp.fid")
    if m and a:
        d = difference_verdict(m, a, floor)
        out.append(_claim("MACVAE transitions are more realistic than ACTOR + linear interpolation given the real S_p "
                          "(transition FID vs disjoint real test)", "within noise" if d == "within noise" else
                          ("holds" if d == "lower" else "does NOT hold"),
                          f"{_n(m[0])} vs {_n(a[0])}; real-vs-real floor {_n(floor and floor[0])}"))
    i = res.get("transition.inertialized.fid")
    if m and i:
        d = difference_verdict(m, i, floor)
        out.append(_claim("MACVAE transitions beat an inertialized blend of ACTOR's motion (transition FID)",
                          "within noise" if d == "within noise" else ("holds" if d == "lower" else "does NOT hold"),
                          f"{_n(m[0])} vs {_n(i[0])}; floor {_n(floor and floor[0])}"))
    pm, pa, pr = (_m(res, f"transition.{k}.peak_jerk") for k in ("macvae", "actor_interp", "real_in_clip"))
    if None not in (pm, pa, pr):
        out.append(_claim("MACVAE's transition peak jerk is closer to real in-clip motion than ACTOR + interpolation's",
                          "holds" if abs(pm - pr) < abs(pa - pr) else "does NOT hold",
                          f"macvae {_n(pm, 1)}, actor_interp {_n(pa, 1)}, real in-clip {_n(pr, 1)} m/s³"))
    jm, jr = _m(res, "seam.macvae.jump_cm"), _m(res, "seam.macvae.jump_real_matched")
    fr = _m(res, "seam.macvae.freeze_ratio")
    if jm is not None and jr is not None:
        out.append(_claim("MACVAE continues S_p without a visible seam (jump within 2x real motion at matched speed, "
                          "freeze ratio >= 0.5)", "holds" if jm <= 2 * jr and (fr or 0) >= 0.5 else "does NOT hold",
                          f"jump {_n(jm, 2)} cm vs real {_n(jr, 2)} cm; freeze ratio {_n(fr, 2)}"))
    lc, top = _m(res, "label_change.macvae.top1"), _m(res, "action.macvae.top1")
    if lc is not None:
        out.append(_claim("MACVAE performs the requested label when it differs from the previous one (top-1 >= 0.5)",
                          "holds" if lc >= 0.5 else "does NOT hold",
                          f"top-1 {_n(lc)} on label changes, {_n(top)} when the label is the real next one"))
    for key, text in (("top1", "Face-front keeps long-term accuracy above zero-canonicalization at the last step"),
                      ("foot_height", "Face-front keeps the feet nearer the ground than zero-canonicalization at the last step")):
        lt = res.get(f"long_term.macvae.{key}")
        if lt and res.get(f"long_term.macvae_zero_canon.{key}"):
            last = len(lt) - 1
            f, z = _m(res, f"long_term.macvae.{key}", last), _m(res, f"long_term.macvae_zero_canon.{key}", last)
            ref = _m(res, "long_term.real_test.foot_height") if key == "foot_height" else None
            holds = f > z if key == "top1" else abs(f - ref) < abs(z - ref)
            out.append(_claim(text, "holds" if holds else "does NOT hold", f"step {last + 1}: face-front {_n(f)}, zero {_n(z)}"))
    fh = res.get("long_term.macvae.foot_height")
    ref = _m(res, "long_term.real_test.foot_height")
    if fh and ref is not None:
        last = len(fh) - 1
        f = _m(res, "long_term.macvae.foot_height", last)
        out.append(_claim("MACVAE keeps the ground under the feet over the sequence (lowest foot within 2 cm of real "
                          "at the last step)", "holds" if abs(f - ref) <= 0.02 else "does NOT hold",
                          f"step {last + 1}: {_n(f)} m vs real test {_n(ref)} m"))
    missing = [k for k in ("macvae_zero_canon", "macvae_prevnet_all", "macvae_shared_latent")
               if k not in res.get("meta", {}).get("methods", [])]
    if missing:
        out.append(_claim("The ablations (face-front vs zero canonicalization, PrevNet on 4 frames vs the whole S_p, "
                          "separate vs shared latents)", "not measured", f"no checkpoint for {', '.join(missing)}"))
    d, p, s = (res.get(f"transition.{k}.fid") for k in ("macvae", "macvae_prevnet_all", "macvae_shared_latent"))
    for other, text in ((p, "PrevNet on the last 4 frames beats PrevNet on the whole S_p (transition FID)"),
                        (s, "Separate transition/action latents beat one shared latent (transition FID)")):
        if d and other:
            v = difference_verdict(d, other, floor)
            out.append(_claim(text, "within noise" if v == "within noise" else ("holds" if v == "lower" else "does NOT hold"),
                              f"{_n(d[0])} vs {_n(other[0])}; floor {_n(floor and floor[0])}"))
    return out


def checks(res: dict) -> dict:
    """Pass/fail targets for what a viewer sees (the next issue's goals); absent inputs -> pass None."""
    def c(value, threshold, op, text):
        if value is None or threshold is None:
            return {"pass": None, "value": value, "threshold": threshold, "text": text}
        ok = value <= threshold if op == "<=" else value >= threshold
        return {"pass": bool(ok), "value": value, "threshold": threshold, "op": op, "text": text}
    jr = _m(res, "seam.macvae.jump_real_matched")
    lt = res.get("long_term.macvae.foot_height") or []
    ref = _m(res, "long_term.real_test.foot_height")
    last = _m(res, "long_term.macvae.foot_height", len(lt) - 1) if lt else None
    return {"seam_jump": c(_m(res, "seam.macvae.jump_cm"), None if jr is None else 2 * jr, "<=",
                           "MACVAE seam jump <= 2 x real in-clip motion at matched speed (cm)"),
            "freeze": c(_m(res, "seam.macvae.freeze_ratio"), 0.5, ">=", "MACVAE freeze ratio >= 0.5"),
            "label_change": c(_m(res, "label_change.macvae.top1"), 0.5, ">=",
                              "MACVAE top-1 on requested label changes >= 0.5"),
            "feet_step_last": c(None if last is None or ref is None else abs(last - ref), 0.02, "<=",
                                "|MACVAE lowest-foot height at the last long-term step - real| <= 0.02 m")}


def _plot(ax_fn, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    ax_fn(ax)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_steps(res: dict, methods, metric: str, ylabel: str, path: Path, ref: float | None = None) -> None:
    def draw(ax):
        for r in methods:
            v = res.get(f"long_term.{r}.{metric}")
            if not v:
                continue
            ks = [k + 1 for k, t in enumerate(v) if t is not None]
            ax.plot(ks, [t[0] for t in v if t is not None], marker="o", ms=3, label=r)
            ax.fill_between(ks, [t[1] for t in v if t is not None], [t[2] for t in v if t is not None], alpha=0.2)
        if ref is not None:
            ax.axhline(ref, color="k", ls="--", lw=1, label="real test")
        ax.set_xlabel("recurrent step")
        ax.set_ylabel(ylabel)
    _plot(draw, path)


def _plot_jerk(res: dict, path: Path) -> None:
    curves = res.get("meta", {}).get("sections", {}).get("boundaries", {}).get("curves", {})

    def draw(ax):
        for name, c in curves.items():
            ax.plot([k - 3 for k in range(len(c))], c, label=name, lw=2 if name.startswith("real") else 1.2,
                    ls="--" if name.startswith("real") else "-")
        ax.axvline(0, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("jerk stencil start relative to the seam - 3 (stencil 0 = last 3 S_p frames + first generated)")
        ax.set_ylabel("max-joint jerk (m/s³), mean over samples")
        ax.set_yscale("log")
    _plot(draw, path)


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def _fid_rows(res: dict, methods: list[str], section: str, floor_key: str, n: int | None, dim: int) -> list[str]:
    floor = res.get(floor_key)
    note = small_sample_note(n, dim) if n else ""
    out = ["| method | FID vs disjoint real test | verdict | FID vs real train |", "|---|---|---|---|",
           f"| real test (half A) vs real test (half B): the floor | {_fmt(floor)} | floor | "
           f"{_fmt(res.get(floor_key.replace('fid_floor', 'fid_floor_train')))} |"]
    for r in methods:
        v = res.get(f"{section}.{r}.fid")
        if v:
            out.append(f"| {r} | {_fmt(v)} | {verdict(v, floor)} | {_fmt(res.get(f'{section}.{r}.fid_train'))} |")
    return out + ([f"Sample: {note}."] if note else [])


def write_report(res: dict, out: str | Path) -> None:
    out = Path(out)
    (out / "eval").mkdir(parents=True, exist_ok=True)
    (out / "eval.json").write_text(json.dumps(_json_safe(res), indent=1, allow_nan=False))
    meta = res.get("meta", {})
    methods = meta.get("methods", [])
    sec = meta.get("sections", {})
    b, lab, lt = sec.get("boundaries", {}), sec.get("labels", {}), sec.get("long_term", {})
    lt_methods = [m for m in methods if res.get(f"long_term.{m}.top1")]
    ref_h = _m(res, "long_term.real_test.foot_height")
    _plot_jerk(res, out / "eval" / "transition_jerk.png")
    for metric, ylabel, ref in (("top1", "recognizer top-1 of the step's action", None),
                                ("foot_height", "mean lowest foot-joint height (m)", ref_h),
                                ("skate_ratio", "foot skate / real", 1.0), ("jump_cm", "seam jump into the step (cm)", None)):
        _plot_steps(res, lt_methods, metric, ylabel, out / "eval" / f"long_term_{metric}.png", ref)
    dim = meta.get("feature_dim", 30)
    seen = b.get("seen_v1_share")
    r = meta.get("recognizer", {})
    lines = ["# Evaluation (python -m export evaluate)", "", f"    {meta.get('command', 'python -m export evaluate')}", "",
             f"Models: {meta.get('models', {})}. Every figure is mean ± half-width of the 95% t-interval over "
             f"repetitions: {b.get('reps')} (boundaries), {lab.get('reps')} (label change), {lt.get('reps')} (long-term). "
             f"Run time {meta.get('seconds', 0) / 60:.1f} min{' (--quick)' if meta.get('settings', {}).get('quick') else ''}.", "",
             f"Test split by take (export/data/take_split.py): {b.get('windows')} real windows = {b.get('boundaries')} distinct "
             f"boundaries; per repetition one crop per boundary, split into disjoint halves of {b.get('half_generated')} "
             f"(generated from) and {b.get('half_reference')} (reference). FID vs train uses {b.get('train_boundaries')} "
             "distinct train boundaries."]
    if seen is not None:
        lines += ["", f"{100 * seen:.1f}% of these test boundaries lie in blocks that the first (block) split put in "
                  "train: a model trained on that split (bundles before 2026-12-22) has seen them, and its figures "
                  "here are optimistic; a model trained on the split by take has not (the seen_v1 / unseen_v1 "
                  "columns tell them apart)."]
    if r:
        lines += ["", f"Recognizer: {r.get('config', {}).get('layers')}-layer GRU, hidden {r.get('config', {}).get('hidden')}, "
                  f"trained on crops of {r.get('config', {}).get('min_crop')}+ frames; accuracy on whole val/test "
                  f"segments {_n(r.get('val_acc'))}/{_n(r.get('test_acc'))}, on {r.get('short_crop')}-frame clips "
                  f"{_n(r.get('val_acc_short'))}/{_n(r.get('test_acc_short'))}; {_n(r.get('train_minutes'), 1)} min."]
    never = meta.get("trained_window_labels", {})
    if never:
        lines += ["", f"Labels never the next action of a MACVAE training window ({never.get('source')}): "
                  f"{', '.join(never.get('never_next', [])) or 'none'}."]
    lines += ["", "## Checks", ""]
    for c in res.get("checks", {}).values():
        tag = "PASS" if c["pass"] else ("FAIL" if c["pass"] is not None else "N/A")
        lines.append(f"- **{tag}** {c['text']}: value {_n(c['value'])}, threshold {_n(c['threshold'])}")
    lines += ["", "## Claims", ""] + claims(res)
    diag = ["macvae_z0"] if any(k.startswith("seam.macvae_z0.") for k in res) else []
    rows = ["real_test"] + methods + diag + list(CONTROLS)
    lines += ["", "## Seams", "", "Seam = last S_p frame s-1 -> first generated frame s (export/evaluation/seams.py). jump: mean "
              "joint displacement (cm); jump_real_matched: real in-clip motion at the same pre-seam speed; jump_max: the "
              "fastest joint (median, p90 over samples); velocity mismatch: |first generated velocity - last S_p velocity| "
              "(m/s) with its matched real value; speed_after: mean joint speed (m/s) over the 4 frames after the seam's jerk "
              "stencil (frames s+3..s+6; the two steps s -> s+2 belong to the seam); freeze ratio: speed_after / real at "
              "matched speed (1 = real, 0 = frozen). real_test: the real continuation of the same S_p; macvae_z0: MACVAE "
              "with zero latent noise.", ""]
    lines += _rows(res, rows, "seam", SEAM_COLS)
    if b.get("short_transition_share") is not None:
        lines += ["", f"{100 * b['short_transition_share']:.0f}% of the test boundaries have a transition shorter than 7 "
                  "frames, so frames s+3..s+6 reach into S_c: hold's freeze ratio is above 0 because its own pop into "
                  "ACTOR's S_c falls there."]
    lines += ["", "Seam jump (cm) on boundaries the first (block) split trained on vs the others:", ""]
    lines += _rows(res, methods + diag, "seam", ("jump_cm_seen_v1", "jump_cm_unseen_v1"))
    lines += ["", "Controls (constructed, not methods): control_random_train = a random real train transition and action "
              "placed on S_p's last frame (real motion that ignores the past pose); control_true_slerp = the slerp "
              "between S_p's last frame and the real S_c's first frame, then the real S_c."]
    lines += ["", "## Transition smoothness (FlowMDM Peak Jerk, Area Under Jerk)", "",
              "Max-joint jerk (L1 over xyz of the third difference, m/s³) of the stencils from 3 frames before the seam "
              "through a 10-frame transition, averaged over samples: PJ = its maximum, AUJ = sum |curve - real in-clip "
              f"mean| / fps (m/s²). Real in-clip mean jerk {_n(meta.get('reference', {}).get('jerk_in_clip_mean'), 1)} m/s³ "
              f"over {meta.get('reference', {}).get('in_clip_stencils')} stencils; stencils across a clip junction "
              f"({meta.get('reference', {}).get('junction_stencils')}, mean {_n(meta.get('reference', {}).get('jerk_junction_mean'), 1)}) "
              "are excluded from it and shown as real_junction. real_in_clip: curves at random in-clip positions, the "
              "same number as a generated sample (the noise floor of PJ/AUJ).", ""]
    lines += _rows(res, ["real_in_clip", "real_junction"] + rows, "transition", ("peak_jerk", "auj", "peak_at_seam"))
    lines += ["", "peak_at_seam: share of samples whose largest jerk is on one of the three stencils across the seam."]
    lines += ["", "![transition jerk](eval/transition_jerk.png)", "", "## Transition FID", "",
              "Recognizer features of the transition clip (T, extended into S_c to 5 frames); each method continues half A, "
              "the reference is the disjoint half B. 'within noise': the mean is at or below the floor's upper bound.", ""]
    lines += _fid_rows(res, methods + diag + list(CONTROLS), "transition", "fid_floor.transition", b.get("half_generated"), dim)
    rt, rj = res.get("transition.control_random_train.fid"), _m(res, "seam.control_random_train.jump_cm")
    if rt:
        ft = res.get("fid_floor_train.transition")
        lines += ["", f"A real train transition that ignores S_p (control_random_train) scores {_fmt(rt)} against real "
                  f"test, next to the real train-vs-test distance {_fmt(ft)} (the floor row's right column) and below "
                  f"MACVAE's {_fmt(res.get('transition.macvae.fid'))}, while its seam jumps {_n(rj, 2)} cm: the FID scores "
                  "the transition clip alone and cannot see whether it continues S_p; the seam metrics can."]
    tr = b.get("feature_trace", {})
    if tr:
        lines += ["", f"Spread of the real test features (trace of the covariance, one per boundary): transition clips "
                  f"{_n(tr.get('transition'))}, actions {_n(tr.get('action'))}."]
    lines += ["", "## Action (S_c) with the real next label", ""]
    lines += _fid_rows(res, methods + diag + list(CONTROLS), "action", "fid_floor.action", b.get("half_generated"), dim)
    lines += ["", f"Top-1 against the real next label, which is the previous label in {_n(_m(res, 'action.real_test.same_label_share'), 2)} "
              "of these samples (so this is mostly 'keep doing the same'; the label-change section below asks for "
              "a different one). seen_v1 / unseen_v1: boundaries the first block split did / did not train on.", ""]
    lines += _rows(res, rows, "action", ("top1", "top1_seen_v1", "top1_unseen_v1"))
    cats = [c for c in CATEGORIES if any(f"label_change.{m}.{c}.top1" in res for m in methods)]
    lines += ["", "## Label change", "", f"Every distinct test boundary's real S_p, a requested label drawn uniformly from the "
              f"other {len(meta.get('labels', [])) - 1} labels, default lengths; {lab.get('requests_per_rep')} requests per "
              f"repetition (by category over all repetitions: {lab.get('category_requests')}). Top-1 against the request:", ""]
    lines += _rows(res, methods, "label_change", ("top1",) + tuple(f"{c}.top1" for c in cats))
    lines += ["", "Restricted to requests of labels the recognizer recognizes on real test segments (top-1 >= 0.8) and "
              "to labels that are S_c of some MACVAE training window (those are "
              f"{_n(_m(res, 'label_change.requests.trained_label_share'), 2)} of the requests):", ""]
    lines += _rows(res, methods, "label_change", ("top1_recognizable", "top1_trained_labels"))
    labels = meta.get("labels", [])
    rows = ["real_test", "actor"] + methods
    lines += ["", "Per label (requests of any category; real_test: real test segments; actor: ACTOR's first step):", "",
              "| label | " + " | ".join(rows) + " |", "|---" * (len(rows) + 1) + "|"]
    for x in labels:
        mark = " (never S_c in MACVAE training)" if x in never.get("never_next", []) else ""
        lines.append(f"| {x}{mark} | " + " | ".join(_fmt(res.get(f"per_label.{m}.{x}.top1"), 2) for m in rows) + " |")
    lines += ["", "## Long-term (label changes at every step, over all labels)", "",
              f"{lt.get('sequences')} sequences x {lt.get('steps')} steps per repetition. Real test: lowest foot "
              f"{_n(ref_h)} m, penetration {_n(_m(res, 'long_term.real_test.penetration'))} m, skate "
              f"{_n(_m(res, 'long_term.real_test.skate'))} m/s (contact: foot joint within 3 cm of its lowest level in the "
              "step and slower than 0.5 m/s; skate = its horizontal speed).", ""]
    steps = len(res.get(f"long_term.{lt_methods[0]}.top1") or []) if lt_methods else 0
    show = sorted({1, 2, min(5, steps), min(10, steps), steps}) if steps else []
    for metric in LONG_COLS:
        lines += [f"{metric} per step:", "", "| method | " + " | ".join(f"step {k}" for k in show) + " |",
                  "|---" * (len(show) + 1) + "|"]
        for m in lt_methods:
            v = res.get(f"long_term.{m}.{metric}") or []
            lines.append(f"| {m} | " + " | ".join(_fmt(v[k - 1] if k - 1 < len(v) else None) for k in show) + " |")
        lines.append("")
    rep = [m for m in lt_methods if res.get(f"long_term_repeat.{m}.foot_height")]
    if rep:
        lines += ["Lowest-foot height per step when every step repeats one label (long_term_repeat; the first "
                  "evaluation's test pairs were mostly such repetitions):", "",
                  "| method | " + " | ".join(f"step {k}" for k in show) + " |", "|---" * (len(show) + 1) + "|"]
        for m in rep:
            v = res[f"long_term_repeat.{m}.foot_height"]
            lines.append(f"| {m} | " + " | ".join(_fmt(v[k - 1] if k - 1 < len(v) else None) for k in show) + " |")
        lines.append("")
    lines += ["Top-1 per category over steps 2..:", ""]
    lines += _rows(res, lt_methods, "long_term_category", tuple(f"{c}.top1" for c in CATEGORIES))
    lines += ["", *[f"![{x}](eval/long_term_{x}.png)" for x in ("top1", "foot_height", "skate_ratio", "jump_cm")], "",
              "## Protocol", "",
              "- One sample per distinct boundary; test takes never appear in training (split by take).",
              "- FIDs are against disjoint real halves; every FID stands beside the real-vs-real floor of the same size.",
              "- ACTOR + interpolation, hold and inertialized get the real S_p; ACTOR's S_c is placed on its last frame "
              "(yaw and horizontal position), as the paper's protocol gives the baselines the real previous motion.",
              "- Rows left out: models without a checkpoint or file (e.g. the ablations when only the bundle is evaluated); "
              "<method>+finish rows exist only when export/finishing exists.", ""]
    (out / "eval.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    """Rewrite eval.md and the plots from an existing eval.json: python -m export eval-report [reports]."""
    ap = argparse.ArgumentParser(prog="python -m export eval-report",
                                 description="Rewrite <reports>/eval.md and <reports>/eval/*.png from its eval.json.")
    ap.add_argument("reports", nargs="?", default="reports", help="the folder holding eval.json (default: reports)")
    out = Path(ap.parse_args(argv).reports)
    write_report(json.loads((out / "eval.json").read_text()), out)
