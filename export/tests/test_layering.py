"""The layering of export/ (issue #13), read from the source with `ast`: every import between our own
modules, lazy ones inside functions included, runs downwards (ALLOWED); there is no import cycle; and no
module imports another module's private (underscore) name.

    geometry <- body <- data <- training <- onnx <- evaluation        models <- training
    geometry <- body <- finishing <- onnx, evaluation   (motion finishing, numpy only)
    (paths: the default locations, importable by all; official: the bring-your-own-checkpoint path, which
     imports only paths; data reads the BABEL label map through official.babel)
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

EXPORT = Path(__file__).resolve().parents[1]

# package (or top-level module) of export/ -> the others its modules may import
ALLOWED: dict[str, set[str]] = {
    "paths": set(),
    "geometry": set(),
    "body": {"paths", "geometry"},
    "data": {"paths", "geometry", "body", "official"},  # official: the BABEL label file reader
    "models": {"geometry"},
    "training": {"paths", "geometry", "body", "data", "models"},
    "finishing": {"geometry", "body"},
    "onnx": {"paths", "geometry", "body", "data", "models", "training", "finishing"},
    "evaluation": {"paths", "geometry", "body", "data", "models", "training", "onnx", "finishing"},
    "official": {"paths"},
    "cli": set(),  # it names the command modules as strings and imports them when a command runs
    "__main__": {"cli"},
    "train": {"training"},  # export/train.py: `python -m export.train` (torchrun -m export.train)
    "": set(),  # export/__init__.py
}


def module_name(path: Path, root: Path = EXPORT) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def stage(module: str) -> str:
    """export.data.corpus -> "data"; export.paths -> "paths"; export -> ""."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".")
    base = base if is_package else base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def read_imports(files: dict[str, Path]) -> tuple[dict[str, set[str]], list[str]]:
    """(module -> our modules it imports, private-name violations) for the modules `files` names."""
    graph: dict[str, set[str]] = {m: set() for m in files}
    private: list[str] = []
    for mod, path in files.items():
        tree = ast.parse(path.read_text(), str(path))
        aliases: set[str] = set()  # local names bound to one of our modules
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name == "export" or a.name.startswith("export."):
                        graph[mod].add(a.name)
                        aliases.add(a.asname or a.name.split(".")[0])
            elif isinstance(node, ast.ImportFrom) and node.module != "__future__":
                target = _resolve(mod, path.name == "__init__.py", node)
                if not (target == "export" or target.startswith("export.")):
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}"
                    if sub in files:  # `from package import module`
                        graph[mod].add(sub)
                        aliases.add(a.asname or a.name)
                    else:
                        graph[mod].add(target)
                        if a.name.startswith("_"):
                            private.append(f"{mod}:{node.lineno} imports {target}.{a.name}")
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                    and node.attr.startswith("_") and not node.attr.startswith("__")):
                private.append(f"{mod}:{node.lineno} uses {node.value.id}.{node.attr}")
    return graph, private


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, or a module importing itself (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def layering_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for a, targets in sorted(graph.items()):
        for b in sorted(targets):
            sa, sb = stage(a), stage(b)
            if sa == sb:
                continue
            if sa not in ALLOWED:
                bad.append(f"{a}: package {sa!r} is not in ALLOWED (add it, with what it may import)")
            elif sb not in ALLOWED[sa]:
                bad.append(f"{a} imports {b}: {sa} may import only {sorted(ALLOWED[sa]) or 'nothing of ours'}")
    return bad


def our_modules(tests: bool = False) -> dict[str, Path]:
    return {module_name(p): p for p in sorted(EXPORT.rglob("*.py"))
            if tests or "tests" not in p.relative_to(EXPORT).parts}


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    g, _ = read_imports(our_modules())
    assert sum(len(v) for v in g.values()) > 100, "the import graph looks empty: is the parser still right?"
    return g


def test_no_import_cycles(graph):
    assert cycles(graph) == []


def test_imports_run_downwards(graph):
    assert layering_violations(graph) == []


def test_every_package_is_in_the_layering():
    stages = {stage(m) for m in our_modules()}
    assert stages <= set(ALLOWED), f"packages missing from ALLOWED: {sorted(stages - set(ALLOWED))}"


def test_no_private_names_cross_modules():
    _, private = read_imports(our_modules(tests=True))
    assert private == []


def test_the_checks_catch_what_they_are_for(tmp_path):
    """A planted cycle, an upward import and a private import are found (the checks can fail)."""
    pkg = tmp_path / "export"
    for d in ("geometry", "evaluation"):
        (pkg / d).mkdir(parents=True)
        (pkg / d / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "geometry" / "a.py").write_text("from . import b\nfrom ..evaluation.c import _hidden\n")
    (pkg / "geometry" / "b.py").write_text("def f():\n    from .a import x\n")
    (pkg / "evaluation" / "c.py").write_text("from ..geometry import a\nprint(a._y)\n")
    files = {module_name(p, pkg): p for p in pkg.rglob("*.py")}
    g, private = read_imports(files)
    assert cycles(g) == [["export.evaluation.c", "export.geometry.a", "export.geometry.b"]]
    assert layering_violations(g) == ["export.geometry.a imports export.evaluation.c: geometry may import only "
                                      "nothing of ours"]
    assert sorted(private) == ["export.evaluation.c:2 uses a._y", "export.geometry.a:2 imports export.evaluation.c._hidden"]
