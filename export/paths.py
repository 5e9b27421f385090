"""Where things live in the checkout: the repository, export/'s git-ignored cache, the shared data;
and sha256_file, how the pipeline names a file's content (the manifest's entries, the wheel pin).

Every default path of the pipeline starts here, so no module depends on where it sits in the package.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CACHE = REPO / "export" / ".cache"  # git-ignored: the corpus, the anny wheel, ONNX variants
CORPUS = CACHE / "corpus"
MODELS = REPO / "public" / "models"
BODY = MODELS / "body.bin"
REPORTS = REPO / "reports"
FIXTURES = REPO / "tests" / "fixtures"
DATA = REPO.parent / "shared" / "data" / "bandai-namco"


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes, read in 1 MiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
