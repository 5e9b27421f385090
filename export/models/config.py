"""Plain-dict form of the model config dataclasses, as saved in every checkpoint and the manifest."""

from __future__ import annotations

from dataclasses import asdict, fields
from typing import Any, TypeVar

T = TypeVar("T")


def config_to_dict(config: Any) -> dict:
    """A config dataclass -> a JSON-ready dict (label and style tuples become lists)."""
    d = asdict(config)
    d["labels"], d["styles"] = list(config.labels), list(config.styles)
    return d


def config_from_dict(cls: type[T], d: dict, kind: str) -> T:
    """Rebuild `cls` from `config_to_dict` output; unknown keys or another model kind are errors."""
    names = {f.name for f in fields(cls) if f.init}
    unknown = set(d) - names - {"kind"}
    if unknown:
        raise ValueError(f"{cls.__name__}.from_dict: unknown keys {sorted(unknown)}")
    if d.get("kind", kind) != kind:
        raise ValueError(f"{cls.__name__}.from_dict: kind must be {kind!r}, got {d.get('kind')!r}")
    return cls(**{k: v for k, v in d.items() if k in names})
