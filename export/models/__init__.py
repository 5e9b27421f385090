"""MACVAE and ACTOR models, their configs and checkpoints.

A checkpoint (torch.save dict) holds: kind ("macvae" | "actor"), config (the config dataclass as a
dict), model (state dict), and optionally optimizer, step, elapsed_s, rng (training state).
    model, config = load_checkpoint(path)     # model in eval mode, on CPU
"""

from __future__ import annotations

import os
from typing import Union

import torch

from .actor import Actor, ActorConfig
from .macvae import MACVAE, MACVAEConfig

Config = Union[MACVAEConfig, ActorConfig]
Model = Union[MACVAE, Actor]

__all__ = ["MACVAE", "MACVAEConfig", "Actor", "ActorConfig", "build_model", "config_from_dict",
           "save_checkpoint", "load_checkpoint", "read_checkpoint"]


def config_from_dict(d: dict) -> Config:
    kind = d.get("kind")
    if kind == "macvae":
        return MACVAEConfig.from_dict(d)
    if kind == "actor":
        return ActorConfig.from_dict(d)
    raise ValueError(f"export.models: unknown model kind {kind!r} (expected 'macvae' or 'actor')")


def build_model(config: Config) -> Model:
    if isinstance(config, MACVAEConfig):
        return MACVAE(config)
    if isinstance(config, ActorConfig):
        return Actor(config)
    raise TypeError(f"export.models.build_model: not a model config: {type(config).__name__}")


def save_checkpoint(path: str, model: Model, extra: dict | None = None) -> None:
    """Write {kind, config, model, **extra} atomically (tmp file + rename)."""
    state = {"kind": model.config.kind, "config": model.config.to_dict(), "model": model.state_dict()}
    state.update(extra or {})
    tmp = f"{path}.tmp"
    torch.save(state, tmp)
    os.replace(tmp, path)


def read_checkpoint(path: str) -> dict:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"export.models.load_checkpoint: no checkpoint at {path!r}")
    state = torch.load(path, map_location="cpu", weights_only=False)
    if not isinstance(state, dict) or "config" not in state or "model" not in state:
        raise ValueError(f"export.models.load_checkpoint: {path!r} is not a MultiAct Web checkpoint "
                         "(needs 'config' and 'model' keys)")
    return state


def load_checkpoint(path: str) -> tuple[Model, Config]:
    """Rebuild the model from the config saved in the checkpoint; returns (model.eval(), config)."""
    state = read_checkpoint(path)
    config = config_from_dict(state["config"])
    model = build_model(config)
    model.load_state_dict(state["model"])
    model.eval()
    return model, config
