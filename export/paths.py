"""Where things live in the checkout: the repository, export/'s git-ignored cache, the shared data.

Every default path of the pipeline starts here, so no module depends on where it sits in the package.
"""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CACHE = REPO / "export" / ".cache"  # git-ignored: the corpus, the anny wheel, ONNX variants
CORPUS = CACHE / "corpus"
MODELS = REPO / "public" / "models"
BODY = MODELS / "body.bin"
REPORTS = REPO / "reports"
FIXTURES = REPO / "tests" / "fixtures"
DATA = REPO.parent / "shared" / "data" / "bandai-namco"
