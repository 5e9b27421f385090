"""reports/eval.json, reports/eval.md and reports/eval/*.png from the results of export/evaluation/evaluate.py.

The markdown states each paper claim as measured here: "holds" or "does NOT hold", with the figures.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ACTION_METRICS = ("fid_train", "fid_test", "top1", "top5", "diversity", "multimodality", "foot_height", "penetration")
TRANSITION_METRICS = ("fid_train", "fid_test", "peak_jerk", "jerk_area")
ACTION_ROWS = ("real_train", "real_test", "macvae", "actor", "macvae_zero_canon", "macvae_prevnet_all",
               "macvae_shared_latent")
TRANSITION_ROWS = ("real_test", "macvae", "actor_interp", "actor_interp_aligned", "macvae_zero_canon",
                   "macvae_prevnet_all", "macvae_shared_latent")
LONG_ROWS = ("macvae", "macvae_zero_canon", "actor_interp", "actor_interp_aligned")


def _fmt(t, digits=3) -> str:
    if t is None:
        return "n/a"
    m, lo, hi = t
    return f"{m:.{digits}f} ± {(hi - lo) / 2:.{digits}f}"


def _table(res: dict, section: str, rows, cols) -> list[str]:
    present = [r for r in rows if any(f"{section}.{r}.{c}" in res for c in cols)]
    lines = ["| method | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for r in present:
        lines.append(f"| {r} | " + " | ".join(_fmt(res.get(f"{section}.{r}.{c}")) for c in cols) + " |")
    return lines


def _mean(res, key, step=None):
    v = res.get(key)
    if v is None:
        return None
    if step is not None:
        if step >= len(v) or v[step] is None:
            return None
        v = v[step]
    return v[0]


def _n(x) -> str:
    return "n/a" if x is None else f"{x:.4g}"


def _claim(text: str, holds: bool | None, figures: str) -> str:
    verdict = "n/a (missing inputs)" if holds is None else ("holds" if holds else "does NOT hold")
    return f"- {text}: **{verdict}** ({figures})"


def claims(res: dict) -> list[str]:
    out = []
    m, a = _mean(res, "transition.macvae.fid_test"), _mean(res, "transition.actor_interp.fid_test")
    out.append(_claim("MACVAE transitions are more realistic than ACTOR + linear interpolation (FID_test)",
                      None if m is None or a is None else m < a, f"{_n(m)} vs {_n(a)}"))
    al = _mean(res, "transition.actor_interp_aligned.fid_test")
    out.append(_claim("MACVAE beats ACTOR + interpolation after aligning too (transition FID_test)",
                      None if m is None or al is None else m < al, f"{_n(m)} vs {_n(al)}"))
    pj, pr = _mean(res, "transition.macvae.peak_jerk"), _mean(res, "transition.real_test.peak_jerk")
    pa = _mean(res, "transition.actor_interp.peak_jerk")
    out.append(_claim("MACVAE's peak transition jerk is closer to real than ACTOR + interpolation's",
                      None if None in (pj, pr, pa) else abs(pj - pr) < abs(pa - pr), f"macvae {_n(pj)}, interp {_n(pa)}, real {_n(pr)}"))
    for step_key, text in (("top1", "Face-front keeps long-term accuracy above zero-canonicalization at the last step"),
                           ("foot_height", "Face-front keeps the feet nearer the ground than zero-canonicalization at the last step")):
        lt = res.get(f"long_term.macvae.{step_key}")
        if lt:
            last = len(lt) - 1
            f, z = _mean(res, f"long_term.macvae.{step_key}", last), _mean(res, f"long_term.macvae_zero_canon.{step_key}", last)
            ref = _mean(res, "action.real_test.foot_height")
            if step_key == "top1":
                holds = None if f is None or z is None else f > z
                fig = f"step {last + 1}: face-front {_n(f)}, zero {_n(z)}"
            else:
                holds = None if None in (f, z, ref) else abs(f - ref) < abs(z - ref)
                fig = f"step {last + 1}: face-front {_n(f)} m, zero {_n(z)} m, real test {_n(ref)} m"
            out.append(_claim(text, holds, fig))
    fh = res.get("long_term.macvae.foot_height")
    ref = _mean(res, "action.real_test.foot_height")
    if fh:
        last = len(fh) - 1
        f = _mean(res, "long_term.macvae.foot_height", last)
        out.append(_claim("Face-front MACVAE keeps the feet on the ground over the whole sequence "
                          "(lowest foot joint within 5 cm of the real test height at the last step)",
                          None if f is None or ref is None else abs(f - ref) <= 0.05,
                          f"step {last + 1}: {_n(f)} m vs real {_n(ref)} m"))
    d, p, s = (_mean(res, f"transition.{k}.fid_test") for k in ("macvae", "macvae_prevnet_all", "macvae_shared_latent"))
    out.append(_claim("PrevNet on the last 4 frames beats PrevNet on the whole S_p (transition FID_test)",
                      None if d is None or p is None else d < p, f"{_n(d)} vs {_n(p)}"))
    out.append(_claim("Separate transition/action latents beat one shared latent (transition FID_test)",
                      None if d is None or s is None else d < s, f"{_n(d)} vs {_n(s)}"))
    d1, s1 = _mean(res, "action.macvae.top1"), _mean(res, "action.macvae_shared_latent.top1")
    out.append(_claim("Separate latents keep action accuracy at least as high as a shared latent",
                      None if d1 is None or s1 is None else d1 >= s1, f"{_n(d1)} vs {_n(s1)}"))
    return out


def _plot_steps(res: dict, metric: str, ylabel: str, path: Path, ref: float | None = None) -> None:
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in LONG_ROWS:
        v = res.get(f"long_term.{r}.{metric}")
        if not v:
            continue
        steps = [k + 1 for k, t in enumerate(v) if t is not None]
        mean = [t[0] for t in v if t is not None]
        ax.plot(steps, mean, marker="o", ms=3, label=r)
        ax.fill_between(steps, [t[1] for t in v if t is not None], [t[2] for t in v if t is not None], alpha=0.2)
    if ref is not None:
        ax.axhline(ref, color="k", ls="--", lw=1, label="real test")
    ax.set_xlabel("recurrent step")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_jerk(res: dict, path: Path) -> None:
    curves = res.get("meta", {}).get("jerk_curves", {})
    off = res.get("meta", {}).get("jerk_curve_offset", 0)
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, c in curves.items():
        xs = [off + k for k, v in enumerate(c) if v is not None]
        ax.plot(xs, [v for v in c if v is not None], label=name, lw=2 if name == "real_test" else 1.2,
                color="k" if name == "real_test" else None)
    ax.axvline(0, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("frame relative to the transition start (20 fps)")
    ax.set_ylabel("mean joint jerk (m/s³)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _json_safe(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def main(argv: list[str] | None = None) -> None:
    """Rewrite eval.md and the plots from an existing eval.json: python -m export eval-report [reports]."""
    ap = argparse.ArgumentParser(prog="python -m export eval-report",
                                 description="Rewrite <reports>/eval.md and <reports>/eval/*.png from its eval.json.")
    ap.add_argument("reports", nargs="?", default="reports", help="the folder holding eval.json (default: reports)")
    out = Path(ap.parse_args(argv).reports)
    write_report(json.loads((out / "eval.json").read_text()), out)


def write_report(res: dict, out: str | Path) -> None:
    out = Path(out)
    (out / "eval").mkdir(parents=True, exist_ok=True)
    (out / "eval.json").write_text(json.dumps(_json_safe(res), indent=1, allow_nan=False))
    ref = _mean(res, "action.real_test.foot_height")
    _plot_steps(res, "top1", "recognizer top-1 of the step's action", out / "eval" / "long_term_top1.png")
    _plot_steps(res, "foot_height", "mean lowest foot-joint height (m)", out / "eval" / "long_term_foot_height.png", ref)
    _plot_steps(res, "transition_fid", "transition FID (vs real test)", out / "eval" / "long_term_transition_fid.png")
    _plot_jerk(res, out / "eval" / "transition_jerk.png")
    meta = res.get("meta", {})
    s = meta.get("settings", {})
    lines = ["# Evaluation (python -m export evaluate)", "",
             "Generated by `export/evaluation/evaluate.py`; every figure is mean ± half-width of the 95% t-interval over "
             f"{meta.get('reps_done', {}).get('action_transition', s.get('reps'))} repetitions for the action and "
             f"transition sections and {meta.get('reps_done', {}).get('long_term', s.get('reps'))} for the long-term one "
             "(official: 20; fewer here because the CPU is the limit). Test split, real clips only (no mirrored copies).",
             f"Windows: train {meta.get('windows', {}).get('train')}, test {meta.get('windows', {}).get('test')}; "
             f"at most {s.get('cap_per_label')} windows per label in each sample; long-term: "
             f"{s.get('long_sequences')} sequences x {s.get('long_steps')} steps per repetition. "
             f"Run time {meta.get('seconds', 0) / 60:.1f} min{' (--quick)' if s.get('quick') else ''}.", ""]
    if "recognizer" in meta:
        r = meta["recognizer"]
        lines += [f"Recognizer: {r.get('config', {}).get('layers')}-layer GRU, hidden {r.get('config', {}).get('hidden')}; "
                  f"val accuracy {r.get('val_acc', float('nan')):.3f}, test accuracy {r.get('test_acc', float('nan')):.3f}, "
                  f"trained {r.get('train_minutes', float('nan')):.1f} min on CPU ({r.get('epochs_run', '?')} epochs, "
                  f"best validation epoch kept)." + (f" Trained on the {r['trained_on_corpus']}; accuracies above are "
                  "on the current build's real val/test segments." if r.get("trained_on_corpus") else ""), ""]
    if meta.get("test_pairs"):
        lines += ["Test-split label pairs (previous -> next: windows), the long-term random walks follow them: " +
                  ", ".join(f"{a} -> {b}: {n}" for a, b, n in meta["test_pairs"]) + ".", ""]
    lines += ["## Checks", ""]
    for c in res.get("checks", {}).values():
        tag = "PASS" if c["pass"] else ("FAIL" if c["pass"] is not None else "N/A")
        lines.append(f"- **{tag}** {c['text']}: value {_n(c['value'])}, threshold {_n(c['threshold'])}")
    lines += ["", "## Paper claims on our data", ""] + claims(res)
    lines += ["", "## Action (S_c)", "", "MACVAE variants get the real S_p of test windows; ACTOR generates one action.",
              "foot_height / penetration: mean over frames of the lowest foot joint's height above z = 0 / depth below it (m).", ""]
    lines += _table(res, "action", ACTION_ROWS, ACTION_METRICS)
    if any(k.startswith("action_segments.") for k in res):
        lines += ["", "### Action on all real single-action segments (supplement)", "",
                  "The test split holds few windows; here every real test segment (cropped to the recognizer's "
                  "120 frames) is a sample, and ACTOR generates each one's label and length.", ""]
        lines += _table(res, "action_segments", ("real_train", "real_test", "actor"), ACTION_METRICS)
    lines += ["", "## Transition", "", "FID on the transition frames only (vs real train / test transitions); "
              "jerk (m/s³) of the 22 body joints over every third-difference stencil touching a transition frame: "
              "peak and area (m/s²).", ""]
    lines += _table(res, "transition", TRANSITION_ROWS, TRANSITION_METRICS)
    lines += ["", "![transition jerk](eval/transition_jerk.png)", "", "## Long-term", ""]
    steps = len(res.get("long_term.macvae.top1") or [])
    if steps:
        show = sorted({1, 2, min(5, steps), min(10, steps), steps})
        for metric in ("top1", "transition_fid", "foot_height", "penetration"):
            lines += [f"{metric} per step:", "", "| method | " + " | ".join(f"step {k}" for k in show) + " |",
                      "|---" * (len(show) + 1) + "|"]
            for r in LONG_ROWS:
                v = res.get(f"long_term.{r}.{metric}")
                if v:
                    lines.append(f"| {r} | " + " | ".join(_fmt(v[k - 1]) for k in show) + " |")
            lines.append("")
    lines += ["![long-term top-1](eval/long_term_top1.png)", "", "![foot height](eval/long_term_foot_height.png)", "",
              "![transition FID per step](eval/long_term_transition_fid.png)", "",
              "## Ablations", "", "Rows macvae (PrevNet on the last 4 frames, separate latents), macvae_prevnet_all, "
              "macvae_shared_latent and macvae_zero_canon in the tables above.", ""]
    rc = meta.get("recognizer", {}).get("config", {})
    lines += ["## Protocol and where it differs from the paper's", "",
              f"- Recognizer: GRU {rc.get('layers', '?')} layers x {rc.get('hidden', '?')} hidden (official 4 x 256) on the "
              "22 body joints relative to the first frame's pelvis, additionally turned so the first frame faces -Y; "
              "30-d tanh penultimate layer = FID features. Trained on the train split's single-action segments "
              "(mirrored copies included), best validation epoch kept. On this 2-core CPU one 64 x 80-frame training "
              "batch took 1.19 s at 4 x 256 and 0.27 s at 2 x 128 (measured under load), so the official size would "
              "have had about a quarter of the epochs in the same time.",
              "- Windows: every crop of a boundary is a sample (the corpus has up to 4 crops per label boundary), so "
              "the test windows hold fewer distinct transitions than windows.",
              "- Multimodality averages over the labels present (the official code divides by all labels).",
              "- Long-term label sequences are random walks over the (previous, next) pairs of the test windows, "
              "with each label's mean test transition/action length; when the pairs alternate between two labels, "
              "odd and even steps carry different labels, so compare steps of equal parity (the check uses steps 2 "
              "and 20).",
              "- Foot height uses the lowest of the ankle and foot (ball) joints, not mesh vertices; the real test "
              "value is the reference for where the ground is.", ""]
    if meta.get("notes"):
        lines += ["## Notes", ""] + [f"- {n}" for n in meta["notes"]] + [""]
    (out / "eval.md").write_text("\n".join(lines) + "\n")


def checks(res: dict) -> dict:
    """The issue's three checks, each {pass, value, threshold, text} (absent inputs -> pass None)."""
    def get(key, i=None):
        v = res.get(key)
        if v is None:
            return None
        v = v[i] if i is not None else v
        return None if v is None else v[0]

    out = {}
    m, a = get("transition.macvae.fid_test"), get("transition.actor_interp.fid_test")
    out["transition_fid"] = _check(m, None if a is None else a / 3, "<=",
                                   "MACVAE transition FID_test <= 1/3 of ACTOR + linear interpolation's")
    m, r = get("action.macvae.top1"), get("action.real_test.top1")
    out["action_top1"] = _check(m, None if r is None else 0.8 * r, ">=", "MACVAE top-1 >= 0.8 x real test top-1")
    lt = res.get("long_term.macvae.top1")
    s2 = get("long_term.macvae.top1", 1) if lt and len(lt) > 1 else None
    sl = get("long_term.macvae.top1", len(lt) - 1) if lt else None
    out["long_term_top1"] = _check(sl, None if s2 is None else 0.8 * s2, ">=",
                                   f"long-term top-1 at step {len(lt) if lt else '?'} >= 0.8 x step 2's")
    return out


def _check(value, threshold, op, text) -> dict:
    if value is None or threshold is None:
        return {"pass": None, "value": value, "threshold": threshold, "text": text}
    ok = value <= threshold if op == "<=" else value >= threshold
    return {"pass": bool(ok), "value": value, "threshold": threshold, "op": op, "text": text}
