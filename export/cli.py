"""`python -m export <command> [options]`: the one command line of the Python side, in pipeline order.

A command is the main(argv) of one module; `python -m export <command> --help` gives its options. The
modules are named here as strings and imported only when their command runs, so this list costs nothing.
"""

from __future__ import annotations

import importlib
import sys
from typing import NamedTuple


class Command(NamedTuple):
    name: str     # what follows `python -m export`, e.g. "corpus" or "official convert"
    module: str   # the module whose main(argv) runs it
    summary: str


PIPELINE: list[tuple[str, list[Command]]] = [
    ("body", [
        Command("body", "export.body.build",
                "public/models/body.bin: the CC0 MakeHuman body on the SMPL-H skeleton (fetches anny==0.6.2)"),
        Command("mannequin", "export.body.mannequin",
                "public/models/mannequin.bin: the page's default body, a gender-neutral CC0 mannequin on body.bin's skeleton"),
        Command("fixtures", "export.onnx.fixtures",
                "tests/fixtures/*.json: cross-language test vectors (rotations, canonicalization, FK, skinning)"),
    ]),
    ("corpus", [
        Command("corpus", "export.data.corpus",
                "export/.cache/corpus/ from ../shared/data/bandai-namco/, and reports/corpus.{json,md}"),
        Command("corpus-report", "export.data.corpus_report", "reports/corpus.{json,md} again from a built corpus"),
        Command("corpus-render", "export.data.corpus_render",
                "PNGs of clips: the source skeleton beside our retargeted body"),
        Command("babel-corpus", "export.data.babel_corpus",
                "a corpus folder from the user's BABEL release JSON + AMASS SMPL-H npz (docs/corpus_format.md)"),
        Command("babel-synthetic", "export.data.babel_synthetic",
                "synthetic files in the BABEL JSON / AMASS npz layouts (tests, trying the BABEL path)"),
    ]),
    ("training", [
        Command("train", "export.training.train",
                "runs/<name>/: MACVAE or ACTOR trained on the corpus (CPU budget, or CUDA / torchrun DDP; resumable)"),
        Command("training-report", "export.training.report", "validation loss vs CPU time of runs (plot + table)"),
    ]),
    ("evaluation", [
        Command("recognizer", "export.evaluation.recognizer_training",
                "runs/recognizer/: the GRU action recognizer the metrics use"),
        Command("evaluate", "export.evaluation.evaluate",
                "reports/eval.{json,md} and reports/eval/*.png: the paper-style evaluation"),
        Command("locomotion", "export.evaluation.locomotion",
                "reports/locomotion.{json,md}: ACTOR first-step skate and ankle lift, pelvis travel over 20-chip timelines"),
        Command("decoder-probe", "export.evaluation.decoder_probe",
                "per label: the judge's top-1 on S_c decoded from its own posterior vs on the real S_c (issue #15)"),
        Command("seam-sweep", "export.evaluation.seam_sweep",
                "the finished seam against finishing's continuous-seam ratio, per bundle (reports/issue15/seam_sweep.*)"),
        Command("eval-report", "export.evaluation.report", "reports/eval.md and its plots again from reports/eval.json"),
        Command("joint-angles", "export.evaluation.joint_angles",
                "local joint angles of real, reconstructed and rolled-out motion (the twisted-waist check)"),
    ]),
    ("bundle", [
        Command("bundle", "export.onnx.bundle",
                "public/models/{manifest.json, macvae.onnx, actor.onnx} and the step fixtures"),
        Command("babel-bundle", "export.onnx.babel_bundle",
                "a model folder (body null) from a BABEL-trained checkpoint, for ?model=<folder>/ (docs/training.md)"),
        Command("onnx", "export.onnx.onnx_export", "one checkpoint to a contract ONNX file"),
        Command("fast-onnx", "export.onnx.fast_attention", "one checkpoint to ONNX in the exact fast decoder form"),
        Command("optimize", "export.onnx.optimize", "graph variants of an ONNX file (optimised, fp16 weights, int8)"),
        Command("variants", "export.evaluation.variants",
                "reports/variants.{json,md}: the bundle's fp16 / int8 variants judged by the evaluation"),
        Command("flops", "export.onnx.flops", "FLOPs of one model step, and the native sgemm peak"),
        Command("bench", "export.onnx.bench", "reports/bench.json (python rows): PyTorch vs onnxruntime per step"),
    ]),
    ("official", [
        Command("official convert", "export.official.convert",
                "the official MultiAct last.pkl to a model folder the page opens (docs/official.md)"),
        Command("official fixture", "export.official.fixture",
                "tests/fixtures/official*: a tiny official-layout model converted, and one step"),
        Command("official synthetic", "export.official.synthetic",
                "a random checkpoint and release checkout in the official layout"),
        Command("official variants", "export.official.variants",
                "fp16-weight and int8 variants of a converted model, and their deviation from fp32"),
        Command("official bench", "export.official.bench",
                "native (onnxruntime Python) step time of converted official models"),
    ]),
]
COMMANDS: dict[str, Command] = {c.name: c for _, group in PIPELINE for c in group}


def usage(prefix: str = "") -> str:
    """The command list (all, or those starting with `prefix`, e.g. "official")."""
    width = max(len(c) for c in COMMANDS)
    lines = [f"usage: python -m export {prefix or '<command>'}{' <command>' if prefix else ''} [options]", ""]
    if not prefix:
        lines += ["The Python side of MultiAct Web, in pipeline order (`python -m export <command> --help` for the",
                  "options of one):", ""]
    for stage, group in PIPELINE:
        group = [c for c in group if c.name.startswith(prefix)]
        if not group:
            continue
        lines.append(f"{stage}:")
        for c in group:
            lines.append(f"  {c.name:<{width}}  {c.summary}")
            lines.append(f"  {'':<{width}}  ({c.module.replace('.', '/')}.py)")
    return "\n".join(lines)


def find(argv: list[str]) -> tuple[Command | None, list[str]]:
    """The command named by the first one or two words of argv, and the rest of argv."""
    for words in (2, 1):
        name = " ".join(argv[:words])
        if len(argv) >= words and name in COMMANDS:
            return COMMANDS[name], argv[words:]
    return None, argv


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage())
        return 0 if argv else 2
    command, rest = find(argv)
    if command is None:
        group = [c for c in COMMANDS if c.startswith(argv[0] + " ")]
        if group:  # `python -m export official [--help]`
            print(usage(argv[0]))
            return 0 if argv[1:2] in (["-h"], ["--help"]) else 2
        print(f"python -m export: unknown command {argv[0]!r} (`python -m export --help` lists them)", file=sys.stderr)
        return 2
    return int(importlib.import_module(command.module).main(rest) or 0)
