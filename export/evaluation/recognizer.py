"""Action recognizer for evaluation (DESIGN §7): a GRU over root-relative joint positions (and, with
`velocity`, their velocities) whose penultimate layer gives the FID features, trained on the real
action segments of the corpus.

As the official evaluator: GRU (official 4 layers, hidden 256) -> last valid step -> linear to 30 ->
tanh (= FID features) -> linear to the classes. Positions are taken relative to the first frame's pelvis;
unlike the official code we also turn the first frame to face -Y (yaw about Z only), so the recognizer
does not depend on where in the world and in which heading a motion starts.

Trained by recognizer_training.py (`python -m export recognizer`).
"""

from __future__ import annotations

import dataclasses
import math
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
    # Also feed the joints' velocities (m/s; 0 at frame 0). Position-only GRUs (the official input, and
    # recognizer 4) put every real wave under raise-up, train segments included (issue #15 note).
    velocity: bool = False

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
        per_frame = config.num_joints * 3 * (2 if config.velocity else 1)
        self.gru = nn.GRU(per_frame, config.hidden, config.layers, batch_first=True)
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
        if self.config.velocity:
            v = torch.zeros_like(x)
            v[:, 1:] = (x[:, 1:] - x[:, :-1]) * self.config.fps  # (B, T, J*3) m/s
            x = torch.cat((x, v), dim=-1)  # (B, T, 2*J*3)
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


def recognizer_path(explicit: str | Path | None, runs: str | Path = "runs") -> Path:
    """The recognizer checkpoint a command uses: --recognizer if given, else <runs>/recognizer/recognizer.pt
    (where `python -m export recognizer` writes by default)."""
    return Path(explicit) if explicit else Path(runs) / "recognizer" / "recognizer.pt"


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
