"""Reads the label facts of a user's MultiAct_RELEASE checkout (nothing is copied or executed).

- data/datautils/babel_label.py: `label` = {BABEL label name: id} (the rows of every official
  action embedding; 'transition' = 4 is the PrevNet token) and `label_over_twenty` (the 53 labels
  the model was trained and evaluated on). Parsed with `ast.literal_eval`, never imported.
- recursive/stats.pkl: {label id: {"tr_len": [...], "S2_len": [...]}} (transition and action
  lengths seen per label; main/generator.py uses int(mean(tr_len)) and int(mean(S2_len)) + 2).
  Unpickled with an allow-list (plain containers and numbers, numpy arrays, torch tensors).
"""

from __future__ import annotations

import ast
import io
import pickle
from dataclasses import dataclass
from pathlib import Path

LABEL_FILE = Path("data/datautils/babel_label.py")
STATS_FILE = Path("recursive/stats.pkl")
TRANSITION = "transition"
_SAFE_BUILTINS = {"dict", "list", "tuple", "set", "frozenset", "int", "float", "bool", "str", "bytes",
                  "bytearray", "complex", "slice", "range"}
_SAFE_GLOBALS = {
    ("collections", "OrderedDict"), ("collections", "defaultdict"), ("_codecs", "encode"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy.core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "scalar"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "scalar"),
    ("torch._utils", "_rebuild_tensor_v2"), ("torch._tensor", "_rebuild_from_type_v2"),
    ("torch.storage", "_load_from_bytes"),
}


class ReleaseError(ValueError):
    """A MultiAct_RELEASE checkout that is missing, incomplete or not as expected."""


@dataclass(frozen=True)
class Release:
    label_map: dict[str, int]  # every BABEL label name -> official id
    used: list[str]  # label_over_twenty, in file order (= our manifest's label order)
    stats: dict[int, dict[str, list[int]]]

    @property
    def used_ids(self) -> list[int]:
        return [self.label_map[name] for name in self.used]


def _literal_assignments(path: Path, names: tuple[str, ...]) -> dict[str, object]:
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    except (OSError, SyntaxError, UnicodeDecodeError) as e:
        raise ReleaseError(f"babel: cannot parse {path}: {e}") from e
    found: dict[str, object] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
            if name in names:
                try:
                    found[name] = ast.literal_eval(node.value)
                except ValueError as e:
                    raise ReleaseError(f"babel: `{name}` in {path} is not a plain literal: {e}") from e
    missing = [n for n in names if n not in found]
    if missing:
        raise ReleaseError(f"babel: {path} defines no {', '.join(missing)}")
    return found


def read_labels(release: Path) -> tuple[dict[str, int], list[str]]:
    """(label map, label_over_twenty) from <release>/data/datautils/babel_label.py, checked."""
    path = Path(release) / LABEL_FILE
    if not path.is_file():
        raise ReleaseError(f"babel: {path} not found - pass the root of a MultiAct_RELEASE checkout")
    return read_label_file(path)


def read_label_file(path: Path) -> tuple[dict[str, int], list[str]]:
    """(label map, label_over_twenty) from a babel_label.py file itself, checked (parsed, never run)."""
    path = Path(path)
    if not path.is_file():
        raise ReleaseError(f"babel: label file {path} not found")
    found = _literal_assignments(path, ("label", "label_over_twenty"))
    label_map, used = found["label"], found["label_over_twenty"]
    if not isinstance(label_map, dict) or not all(isinstance(k, str) and isinstance(v, int) for k, v in label_map.items()):
        raise ReleaseError(f"babel: `label` in {path} is not a {{name: int}} dict")
    if not isinstance(used, list) or not all(isinstance(n, str) for n in used):
        raise ReleaseError(f"babel: `label_over_twenty` in {path} is not a list of names")
    unknown = [n for n in used if n not in label_map]
    if unknown:
        raise ReleaseError(f"babel: labels {unknown[:5]} of label_over_twenty are not in `label`")
    if len(set(used)) != len(used):
        raise ReleaseError("babel: label_over_twenty has duplicates")
    if label_map.get(TRANSITION) != 4:
        raise ReleaseError(f"babel: expected 'transition': 4 in `label` (generator.py hard-codes 4), "
                           f"got {label_map.get(TRANSITION)!r}")
    return label_map, used


class _AllowListUnpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str):
        allowed = (module == "builtins" and name in _SAFE_BUILTINS) or (module, name) in _SAFE_GLOBALS \
            or (module == "torch" and name.endswith("Storage"))
        if not allowed:
            raise ReleaseError(f"babel: stats.pkl wants {module}.{name}, which is not allowed")
        return super().find_class(module, name)


def _int_list(value: object, where: str) -> list[int]:
    try:
        out = [int(v) for v in (value.tolist() if hasattr(value, "tolist") else value)]
    except (TypeError, ValueError) as e:
        raise ReleaseError(f"babel: {where} is not a list of lengths: {e}") from e
    if not out:
        raise ReleaseError(f"babel: {where} is empty")
    return out


def read_stats(release: Path) -> dict[int, dict[str, list[int]]]:
    """{label id: {"tr_len": [...], "S2_len": [...]}} from <release>/recursive/stats.pkl."""
    path = Path(release) / STATS_FILE
    if not path.is_file():
        raise ReleaseError(f"babel: {path} not found")
    try:
        raw = _AllowListUnpickler(io.BytesIO(path.read_bytes())).load()
    except ReleaseError:
        raise
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        raise ReleaseError(f"babel: cannot unpickle {path}: {e}") from e
    if not isinstance(raw, dict):
        raise ReleaseError(f"babel: {path} holds a {type(raw).__name__}, expected a dict by label id")
    stats: dict[int, dict[str, list[int]]] = {}
    for key, entry in raw.items():
        if not isinstance(entry, dict) or "tr_len" not in entry or "S2_len" not in entry:
            raise ReleaseError(f"babel: stats.pkl entry {key!r} lacks tr_len / S2_len")
        stats[int(key)] = {k: _int_list(entry[k], f"stats.pkl[{key!r}][{k!r}]") for k in ("tr_len", "S2_len")}
    return stats


def read_release(release: Path) -> Release:
    label_map, used = read_labels(release)
    return Release(label_map, used, read_stats(release))


def default_lengths(rel: Release) -> tuple[dict[str, dict[str, int]], list[str]]:
    """Per used label {transition: int(mean tr_len), action: int(mean S2_len)} (generator.py's
    rounding, without its +2). Labels absent from stats.pkl get the mean over the others; their
    names are returned second."""
    out: dict[str, dict[str, int]] = {}
    missing = [n for n in rel.used if rel.label_map[n] not in rel.stats]
    present = [rel.stats[rel.label_map[n]] for n in rel.used if n not in missing]
    if not present:
        raise ReleaseError("babel: stats.pkl has none of the label_over_twenty labels")
    for name in rel.used:
        s = rel.stats.get(rel.label_map[name])
        if s is None:
            tr = sum(sum(p["tr_len"]) / len(p["tr_len"]) for p in present) / len(present)
            s2 = sum(sum(p["S2_len"]) / len(p["S2_len"]) for p in present) / len(present)
        else:
            tr, s2 = sum(s["tr_len"]) / len(s["tr_len"]), sum(s["S2_len"]) / len(s["S2_len"])
        out[name] = {"transition": int(tr), "action": int(s2)}
    return out, missing
