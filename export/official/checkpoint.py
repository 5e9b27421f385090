"""Loading and checking an official MultiAct checkpoint (`last.pkl`, a torch.save'd state dict of
DataParallel(CVAE): keys `module.<name>`; a prefix-free dict is accepted too).

Every failure raises CheckpointError with what is wrong: not a file, not a PyTorch checkpoint,
not a state dict, missing / unexpected keys, wrong shapes, or a decoder positional-encoding buffer
that differs from the official formula.
"""

from __future__ import annotations

import pickle
import re
from collections.abc import Mapping
from pathlib import Path

import torch

from export.official import posenc
from export.official.replica import CVAE, OfficialConfig

PREFIX = "module."
_SHOW = 6  # how many offending keys a message lists


class CheckpointError(ValueError):
    """An official checkpoint that cannot be used, with the reason."""


def _first_line(e: Exception) -> str:
    text = str(e).splitlines()[0] if str(e) else ""
    return text if "weights_only" not in text else "not a torch file"


def _listing(keys: list[str]) -> str:
    more = f" ... and {len(keys) - _SHOW} more" if len(keys) > _SHOW else ""
    return ", ".join(keys[:_SHOW]) + more


def load_state_dict(path: Path) -> dict[str, torch.Tensor]:
    """torch.load (weights only, CPU) and strip `module.`; raise CheckpointError when unusable."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint: {path} is not a file")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        # A pickle of other Python objects (torch's own text suggests weights_only=False, which runs
        # the pickle's code: this command never does that).
        raise CheckpointError(f"checkpoint: {path} is not a PyTorch checkpoint: torch.load(weights_only=True) "
                              "found Python objects other than tensors in it (an official last.pkl holds only "
                              "a state dict of tensors)") from e
    except Exception as e:  # noqa: BLE001 - report any loader failure
        raise CheckpointError(f"checkpoint: {path} is not a PyTorch checkpoint (torch.load(weights_only=True) "
                              f"could not read it: {type(e).__name__}: {_first_line(e)})") from e
    if not isinstance(obj, Mapping):
        raise CheckpointError(f"checkpoint: {path} holds a {type(obj).__name__}, not a state dict")
    bad = [str(k) for k, v in obj.items() if not isinstance(k, str) or not isinstance(v, torch.Tensor)]
    if bad or not obj:
        raise CheckpointError(f"checkpoint: {path} is not a state dict of tensors"
                              + (f" (entries {_listing(bad)})" if bad else " (it is empty)"))
    prefixed = [k.startswith(PREFIX) for k in obj]
    if any(prefixed) and not all(prefixed):
        raise CheckpointError(f"checkpoint: {path} mixes keys with and without '{PREFIX}'")
    return {k[len(PREFIX):] if k.startswith(PREFIX) else k: v for k, v in obj.items()}


def infer_config(state: Mapping[str, torch.Tensor], nhead: int) -> OfficialConfig:
    """Config from the shapes (for reduced synthetic checkpoints); nhead cannot be inferred."""
    try:
        n, d = state["priornet.mean_actions.weight"].shape
        k = state["priornet.pre_coder1.weight"].shape[1] // 159
        ff = state["decoder.decoder.layers.0.linear1.weight"].shape[0]
    except (KeyError, ValueError) as e:
        raise CheckpointError(f"checkpoint: cannot infer the configuration, missing or odd key {e}") from e

    def count(pattern: str) -> int:
        return len({m.group(1) for key in state if (m := re.match(pattern, key))})

    return OfficialConfig(num_labels=int(n), embed_dim=int(d), nhead=nhead, dim_feedforward=int(ff),
                          enc_layers=count(r"encoder\.encoder\.layers\.(\d+)\."),
                          dec_layers=count(r"decoder\.decoder\.layers\.(\d+)\."), s1_end_len=int(k))


def check_against(state: Mapping[str, torch.Tensor], model: torch.nn.Module, what: str) -> None:
    """Raise CheckpointError naming missing / unexpected keys and shape mismatches vs `model`."""
    expected = model.state_dict()
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    shapes = [f"{k} {tuple(state[k].shape)} (expected {tuple(v.shape)})"
              for k, v in expected.items() if k in state and tuple(state[k].shape) != tuple(v.shape)]
    problems = []
    if missing:
        problems.append(f"{len(missing)} missing keys: {_listing(missing)}")
    if unexpected:
        problems.append(f"{len(unexpected)} unexpected keys: {_listing(unexpected)}")
    if shapes:
        problems.append(f"{len(shapes)} wrong shapes: {_listing(shapes)}")
    if problems:
        raise CheckpointError(f"checkpoint: not the official MultiAct CVAE layout for {what}: " + "; ".join(problems))


def check_positional_table(state: Mapping[str, torch.Tensor], cfg: OfficialConfig, tol: float = 1e-4) -> float:
    """Max |pe - formula| of decoder.pos_enc.pe; CheckpointError above tol (the graph recomputes it)."""
    pe = state["decoder.pos_enc.pe"].float()
    err = float((pe - posenc.layered_table(cfg.max_input_len, cfg.embed_dim)).abs().max())
    if not err <= tol:
        raise CheckpointError(f"checkpoint: decoder.pos_enc.pe differs from the official layered encoding "
                              f"by {err:.3g} (> {tol}); the in-graph encoding would not match it")
    return err


def load_model(path: Path, cfg: OfficialConfig | None = None, nhead: int = 4) -> tuple[CVAE, dict]:
    """Load last.pkl into the replica (strict). cfg None: infer the shapes (synthetic, reduced)."""
    state = load_state_dict(path)
    if cfg is None:
        cfg = infer_config(state, nhead)
    model = CVAE(cfg)
    check_against(state, model, f"{cfg}")
    pe_err = check_positional_table(state, cfg)
    model.load_state_dict(state, strict=True)
    model.eval()
    return model, {"config": cfg, "pe_max_abs_diff": pe_err, "tensors": len(state)}
