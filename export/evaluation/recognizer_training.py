"""Train the evaluation action recognizer (recognizer.py) on the real action segments of the corpus.

    python -m export recognizer [--corpus DIR] [--out runs/recognizer] [--layers 4 --hidden 256] [--no-velocity]

Input: root-relative joint positions and (by default) their velocities (recognizer.RecognizerConfig.velocity).
AdamW + cross-entropy on random crops of each segment (length log-uniform in [min_crop, max_len], so the
5-10-frame transition clips the evaluation scores are as familiar as whole actions; issue #14); the
weights of the best validation accuracy (mean of whole-segment and SHORT_CROP-frame accuracy) are kept. Writes runs/recognizer/
recognizer.pt, summary.json (val / test accuracy, epochs) and train.log.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

from . import eval_data
from .recognizer import ActionRecognizer, RecognizerConfig, SegmentSet, save_recognizer


def _crop_batch(data: SegmentSet, idx: np.ndarray, cfg: RecognizerConfig, rng: np.random.Generator,
                train: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Cut each segment to at most max_len frames (random sub-window and length when training,
    the first max_len frames otherwise) and pad the batch to its longest crop."""
    lens = data.lengths[idx]
    if train:
        hi = np.minimum(lens, cfg.max_len)
        lo = np.minimum(hi, cfg.min_crop)
        crop = np.floor(np.exp(rng.uniform(np.log(lo), np.log(hi + 1)))).astype(np.int64)
        crop = np.clip(crop, lo, hi)
        start = rng.integers(0, lens - crop + 1)
    else:
        crop = np.minimum(lens, cfg.max_len)
        start = np.zeros_like(crop)
    t = int(crop.max())
    out = np.zeros((len(idx), t) + data.joints.shape[2:], np.float32)
    for k, (i, s, c) in enumerate(zip(idx, start, crop)):
        out[k, :c] = data.joints[i, s:s + c]
    return torch.from_numpy(out), torch.from_numpy(crop.astype(np.int64)), torch.from_numpy(data.labels[idx].astype(np.int64))


SHORT_CROP = 8  # frames: the length of a typical transition clip, for the short-clip accuracy


def evaluate_accuracy(model: ActionRecognizer, data: SegmentSet, crop: int | None = None) -> float:
    """Top-1 on each segment's first max_len frames, or (crop=n) on its n central frames."""
    cfg = model.config
    idx = np.arange(len(data.lengths))
    if crop is None:
        j, ln, lab = _crop_batch(data, idx, cfg, np.random.default_rng(0), train=False)
    else:
        ln = np.minimum(data.lengths, crop)
        start = (data.lengths - ln) // 2
        j = np.zeros((len(idx), int(ln.max(initial=1))) + data.joints.shape[2:], np.float32)
        for k, (s, n) in enumerate(zip(start, ln)):
            j[k, :n] = data.joints[k, s:s + n]  # (n, J, 3) central frames of segment k
        lab = torch.from_numpy(data.labels.astype(np.int64))
    logits, _ = model.predict(j, ln)
    return float(np.mean(logits.argmax(1) == lab.numpy())) if len(idx) else float("nan")


def train_recognizer(cfg: RecognizerConfig, train: SegmentSet, val: SegmentSet, log=print,
                     ) -> tuple[ActionRecognizer, list[dict]]:
    """AdamW + cross-entropy on random crops; keeps the weights of the best validation accuracy (mean
    of whole-segment and SHORT_CROP-frame accuracy).
    Stops after cfg.epochs or cfg.max_minutes, whichever comes first."""
    if len(train.lengths) == 0 or len(val.lengths) == 0:
        raise ValueError(f"recognizer.train_recognizer: empty split (train {len(train.lengths)}, val {len(val.lengths)})")
    c = len(cfg.labels)
    for name, s in (("train", train), ("val", val)):
        if s.labels.min() < 0 or s.labels.max() >= c:
            raise ValueError(f"recognizer.train_recognizer: {name} labels outside [0, {c})")
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model = ActionRecognizer(cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    loss_fn = nn.CrossEntropyLoss()
    history: list[dict] = []
    best = (-1.0, None)
    t0 = time.time()
    order = np.argsort(train.lengths, kind="stable")  # batches of similar length pad little
    for epoch in range(cfg.epochs):
        model.train()
        chunks = [order[i:i + cfg.batch_size] for i in range(0, len(order), cfg.batch_size)]
        rng.shuffle(chunks)
        tot, right, n = 0.0, 0, 0
        for chunk in chunks:
            j, ln, lab = _crop_batch(train, chunk, cfg, rng, train=True)
            logits, _ = model(j, ln)
            loss = loss_fn(logits, lab)
            opt.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            tot += float(loss.detach()) * len(chunk)
            right += int((logits.argmax(1) == lab).sum())
            n += len(chunk)
        val_acc, val_short = evaluate_accuracy(model, val), evaluate_accuracy(model, val, SHORT_CROP)
        rec = {"epoch": epoch, "loss": tot / n, "train_acc": right / n, "val_acc": val_acc,
               "val_acc_short": val_short, "minutes": (time.time() - t0) / 60}
        history.append(rec)
        log(json.dumps(rec))
        score = (val_acc + val_short) / 2  # kept: the best mean of whole-segment and short-clip accuracy
        if score > best[0]:
            best = (score, {k: v.clone() for k, v in model.state_dict().items()})
        if rec["minutes"] >= cfg.max_minutes:
            log(f"recognizer: time budget {cfg.max_minutes} min reached after epoch {epoch}")
            break
    model.load_state_dict(best[1])
    model.eval()
    return model, history


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export recognizer", description=__doc__.split("\n")[0])
    ap.add_argument("--corpus", default=None, help="corpus cache folder (default: export/.cache/corpus)")
    ap.add_argument("--out", default="runs/recognizer")
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--epochs", type=int, default=60)
    ap.add_argument("--max-minutes", type=float, default=10.0)
    ap.add_argument("--no-mirrored", action="store_true", help="train on real clips only")
    ap.add_argument("--min-crop", type=int, default=RecognizerConfig.min_crop,
                    help="shortest training crop in frames (the evaluation scores clips of 5+ frames)")
    ap.add_argument("--velocity", action=argparse.BooleanOptionalAction, default=True,
                    help="also feed joint velocities (RecognizerConfig.velocity; --no-velocity: positions only, "
                         "as the official evaluator and recognizers before 2026-12-25)")
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log_file = open(out / "train.log", "a")

    def log(msg: str) -> None:
        print(msg, flush=True)
        log_file.write(msg + "\n")
        log_file.flush()

    t0 = time.time()
    data = eval_data.load_eval_data(args.corpus)
    train = data.segments("train", mirrored=not args.no_mirrored)
    val = data.segments("val", mirrored=False)
    test = data.segments("test", mirrored=False)
    log(f"recognizer: segments train {len(train.lengths)} val {len(val.lengths)} test {len(test.lengths)}; "
        f"labels {data.labels}; prepared in {time.time() - t0:.1f}s")
    cfg = RecognizerConfig(labels=list(data.labels), layers=args.layers, hidden=args.hidden, epochs=args.epochs,
                           max_minutes=args.max_minutes, min_crop=args.min_crop, trained_on=str(data.source),
                           velocity=args.velocity)
    t1 = time.time()
    model, history = train_recognizer(cfg, train, val, log)
    minutes = (time.time() - t1) / 60
    val_acc, test_acc = evaluate_accuracy(model, val), evaluate_accuracy(model, test)
    short = {"val": evaluate_accuracy(model, val, SHORT_CROP), "test": evaluate_accuracy(model, test, SHORT_CROP)}
    save_recognizer(out / "recognizer.pt", model, history)
    summary = {"val_acc": val_acc, "test_acc": test_acc, "short_crop": SHORT_CROP, "val_acc_short": short["val"],
               "test_acc_short": short["test"], "train_minutes": minutes, "epochs_run": len(history),
               "best_epoch": int(np.argmax([h["val_acc"] + h["val_acc_short"] for h in history])),
               "segments": {"train": len(train.lengths), "val": len(val.lengths), "test": len(test.lengths)},
               "config": dataclasses.asdict(cfg), "threads": args.threads}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    log(f"recognizer: val acc {val_acc:.4f} test acc {test_acc:.4f} ({SHORT_CROP}-frame clips: val {short['val']:.4f} "
        f"test {short['test']:.4f}) training {minutes:.1f} min -> {out / 'recognizer.pt'}")
