"""Action recognizer for evaluation (DESIGN §7): a GRU over root-relative joint positions whose
penultimate layer gives the FID features, trained on the real action segments of the corpus.

As the official evaluator: GRU (official 4 layers, hidden 256) -> last valid step -> linear to 30 ->
tanh (= FID features) -> linear to the classes. Positions are taken relative to the first frame's pelvis;
unlike the official code we also turn the first frame to face -Y (yaw about Z only), so the recognizer
does not depend on where in the world and in which heading a motion starts.

Train: `python -m export.recognizer [--corpus DIR] [--out runs/recognizer] [--layers 4 --hidden 256]`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

BODY_JOINTS = 22  # pelvis .. right_wrist (DESIGN §2); the fingers add nothing for action labels
LEFT_HIP, RIGHT_HIP = 1, 2


@dataclass
class RecognizerConfig:
    labels: list[str]
    num_joints: int = BODY_JOINTS
    hidden: int = 256
    layers: int = 4
    feature_dim: int = 30
    max_len: int = 120
    min_crop: int = 5  # training crops: length log-uniform in [min_crop, min(segment, max_len)] frames
    epochs: int = 60
    batch_size: int = 64
    lr: float = 5e-4
    weight_decay: float = 1e-2
    seed: int = 0
    max_minutes: float = 10.0
    fps: int = 20
    trained_on: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.labels) < 2:
            raise ValueError(f"recognizer.RecognizerConfig: need at least 2 labels, got {self.labels}")
        for name in ("num_joints", "hidden", "layers", "feature_dim", "max_len", "batch_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"recognizer.RecognizerConfig: {name} must be >= 1, got {getattr(self, name)}")


def normalize_joints(joints: torch.Tensor) -> torch.Tensor:
    """(B, T, J, 3) world joints (Z up) -> same shape, relative to frame 0's pelvis and turned about Z
    so that frame 0 faces -Y (facing = across-hips x up, across = left_hip - right_hip)."""
    if joints.ndim != 4 or joints.shape[-1] != 3 or joints.shape[2] <= RIGHT_HIP:
        raise ValueError(f"recognizer.normalize_joints: expected (B, T, J>=3, 3), got {tuple(joints.shape)}")
    rel = joints - joints[:, :1, :1, :]  # (B, T, J, 3) minus (B, 1, 1, 3)
    across = joints[:, 0, LEFT_HIP, :2] - joints[:, 0, RIGHT_HIP, :2]  # (B, 2)
    # forward = across x z = (a_y, -a_x); its heading phi; rotate by theta = -pi/2 - phi
    phi = torch.atan2(-across[:, 0], across[:, 1])
    theta = -math.pi / 2 - phi
    c, s = torch.cos(theta), torch.sin(theta)
    x, y = rel[..., 0], rel[..., 1]
    c, s = c[:, None, None], s[:, None, None]  # (B, 1, 1)
    return torch.stack([c * x - s * y, s * x + c * y, rel[..., 2]], dim=-1)


class ActionRecognizer(nn.Module):
    def __init__(self, config: RecognizerConfig):
        super().__init__()
        self.config = config
        self.gru = nn.GRU(config.num_joints * 3, config.hidden, config.layers, batch_first=True)
        self.feature = nn.Linear(config.hidden, config.feature_dim)
        self.classify = nn.Linear(config.feature_dim, len(config.labels))

    def _check(self, joints: torch.Tensor, lengths: torch.Tensor) -> None:
        j = self.config.num_joints
        if joints.ndim != 4 or joints.shape[2] < j or joints.shape[3] != 3:
            raise ValueError(f"recognizer.ActionRecognizer: expected joints (B, T, >={j}, 3), got {tuple(joints.shape)}")
        if lengths.shape != (joints.shape[0],):
            raise ValueError(f"recognizer.ActionRecognizer: lengths shape {tuple(lengths.shape)} != ({joints.shape[0]},)")
        if lengths.numel() and (int(lengths.min()) < 1 or int(lengths.max()) > joints.shape[1]):
            raise ValueError(f"recognizer.ActionRecognizer: lengths {int(lengths.min())}..{int(lengths.max())} "
                             f"outside [1, {joints.shape[1]}]")

    def forward(self, joints: torch.Tensor, lengths: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """joints (B, T, J, 3) world positions, frames [0, lengths[b]) valid -> (logits (B, C), features (B, F))."""
        lengths = torch.as_tensor(lengths, dtype=torch.long)
        self._check(joints, lengths)
        x = normalize_joints(joints[:, :, : self.config.num_joints].float())
        b, t = x.shape[:2]
        x = x.reshape(b, t, -1)  # (B, T, J*3)
        out, _ = self.gru(x)  # (B, T, H); causal, so padding after the last valid frame is ignored
        last = out[torch.arange(b), lengths - 1]  # (B, H)
        feat = torch.tanh(self.feature(last))
        return self.classify(feat), feat

    @torch.no_grad()
    def predict(self, joints: np.ndarray | torch.Tensor, lengths, batch: int = 256) -> tuple[np.ndarray, np.ndarray]:
        """Batched inference in eval mode -> (logits (N, C), features (N, F)) as numpy."""
        self.eval()
        joints = torch.as_tensor(np.asarray(joints) if not torch.is_tensor(joints) else joints)
        lengths = torch.as_tensor(np.asarray(lengths), dtype=torch.long)
        logits, feats = [], []
        for i in range(0, joints.shape[0], batch):
            ln = lengths[i:i + batch]
            tmax = int(ln.max())
            lg, ft = self(joints[i:i + batch, :tmax], ln)
            logits.append(lg.numpy())
            feats.append(ft.numpy())
        c, f = len(self.config.labels), self.config.feature_dim
        if not logits:
            return np.zeros((0, c), np.float32), np.zeros((0, f), np.float32)
        return np.concatenate(logits), np.concatenate(feats)


def save_recognizer(path: str | Path, model: ActionRecognizer, history: list[dict] | None = None) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({"format": "multiact-recognizer", "config": dataclasses.asdict(model.config),
                "state_dict": model.state_dict(), "history": history or []}, path)


def load_recognizer(path: str | Path) -> tuple[ActionRecognizer, RecognizerConfig]:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recognizer.load_recognizer: no checkpoint at {path}")
    data = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(data, dict) or data.get("format") != "multiact-recognizer":
        raise ValueError(f"recognizer.load_recognizer: {path} is not a recognizer checkpoint")
    config = RecognizerConfig(**data["config"])
    model = ActionRecognizer(config)
    model.load_state_dict(data["state_dict"])
    model.eval()
    return model, config


@dataclass
class SegmentSet:
    """Padded action segments: joints (N, T, J, 3) float32, lengths (N,), labels (N,)."""
    joints: np.ndarray
    lengths: np.ndarray
    labels: np.ndarray

    def __post_init__(self) -> None:
        n = self.joints.shape[0]
        if self.joints.ndim != 4 or self.lengths.shape != (n,) or self.labels.shape != (n,):
            raise ValueError(f"recognizer.SegmentSet: inconsistent shapes joints {self.joints.shape}, "
                             f"lengths {self.lengths.shape}, labels {self.labels.shape}")
        if n and (self.lengths.min() < 1 or self.lengths.max() > self.joints.shape[1]):
            raise ValueError(f"recognizer.SegmentSet: lengths outside [1, {self.joints.shape[1]}]")


def _crop_batch(data: SegmentSet, idx: np.ndarray, cfg: RecognizerConfig, rng: np.random.Generator,
                train: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Cut each segment to at most max_len frames (random sub-window and length when training,
    the first max_len frames otherwise) and pad the batch to its longest crop. Training crop lengths
    are log-uniform in [min_crop, min(length, max_len)], so the 5-10-frame transition clips the
    evaluation scores are as familiar to the recognizer as whole actions (issue #14)."""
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
            j[k, :n] = data.joints[k, s:s + n]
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
    from export import eval_data  # corpus -> joint segments (kept out of this module)

    ap = argparse.ArgumentParser(description="Train the evaluation action recognizer.")
    ap.add_argument("--corpus", default=None, help="corpus cache folder (default: export/.cache/corpus)")
    ap.add_argument("--out", default="runs/recognizer")
    ap.add_argument("--layers", type=int, default=4)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--epochs", type=int, default=60)
    ap.add_argument("--max-minutes", type=float, default=10.0)
    ap.add_argument("--no-mirrored", action="store_true", help="train on real clips only")
    ap.add_argument("--min-crop", type=int, default=RecognizerConfig.min_crop,
                    help="shortest training crop in frames (the evaluation scores clips of 5+ frames)")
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
                           max_minutes=args.max_minutes, min_crop=args.min_crop, trained_on=str(data.source))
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


if __name__ == "__main__":
    main()
