"""ModelConfig: the fields and checks MACVAE's and ACTOR's configs share, and the plain-dict form of
both, as saved in every checkpoint and in the manifest (`config`).

A subclass adds its own fields after these twelve, then `kind` (field(default=..., init=False)) last, so
the saved dict keeps the key order it always had; it extends `problem` with its own checks.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import ClassVar, TypeVar

T = TypeVar("T", bound="ModelConfig")


@dataclass
class ModelConfig:
    labels: tuple[str, ...]
    styles: tuple[str, ...] = ()
    use_style: bool = False
    window: int = 120
    frame_dim: int = 315
    d_model: int = 128          # also the latent size
    n_heads: int = 4
    enc_layers: int = 2
    dec_layers: int = 2
    ff: int = 512
    dropout: float = 0.1
    activation: str = "gelu"

    D_MODEL_MULTIPLE: ClassVar[int] = 2  # d_model must be a multiple of this and of n_heads (sinusoids: pairs)

    def __post_init__(self):
        self.labels = tuple(self.labels)
        self.styles = tuple(self.styles)
        bad = self.problem()
        if bad:
            raise ValueError(f"{type(self).__name__}: {bad}")

    def problem(self) -> str | None:
        """What is wrong with these values (the first thing found), or None."""
        if not self.labels:
            return "labels must not be empty"
        if self.use_style and not self.styles:
            return "use_style needs a non-empty styles list"
        if self.d_model % self.D_MODEL_MULTIPLE or self.d_model % self.n_heads:
            return (f"d_model {self.d_model} must be a multiple of {self.D_MODEL_MULTIPLE} and of n_heads "
                    f"{self.n_heads}")
        if self.frame_dim != 315:
            return f"frame_dim must be 315, got {self.frame_dim}"
        return None

    @property
    def latent(self) -> int:
        return self.d_model

    def to_dict(self) -> dict:
        """A JSON-ready dict (label and style tuples become lists), `kind` included."""
        d = asdict(self)
        d["labels"], d["styles"] = list(self.labels), list(self.styles)
        return d

    @classmethod
    def from_dict(cls: type[T], d: dict) -> T:
        """Rebuild from `to_dict` output; unknown keys or another model kind are errors."""
        kind = cls.kind  # the subclass's field default
        names = {f.name for f in fields(cls) if f.init}
        unknown = set(d) - names - {"kind"}
        if unknown:
            raise ValueError(f"{cls.__name__}.from_dict: unknown keys {sorted(unknown)}")
        if d.get("kind", kind) != kind:
            raise ValueError(f"{cls.__name__}.from_dict: kind must be {kind!r}, got {d.get('kind')!r}")
        return cls(**{k: v for k, v in d.items() if k in names})
