"""The whole BABEL path on synthetic files in the BABEL JSON / AMASS npz layouts: corpus -> 2 training
steps (python -m export train) -> ONNX export + bundle (python -m export babel-bundle) -> the page's
manifest loader and MultiAct loop accept the folder (tests/unit/core/modelFolder.test.ts, vitest)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from export.data import babel_corpus, babel_synthetic
from export.models import read_checkpoint
from export.onnx import babel_bundle
from export.training import train

pytestmark = pytest.mark.usefixtures("one_thread")
REPO = Path(__file__).resolve().parents[3]
TINY = ["--d-model", "16", "--layers", "1", "--ff", "32"]


def test_babel_corpus_to_a_folder_the_page_opens(tmp_path, capsys):
    files = babel_synthetic.write(tmp_path / "src", sequences=4, seed=2, seconds=(8.0, 10.0))
    corpus = tmp_path / "corpus"
    babel_corpus.build(Path(files["babel"]), Path(files["amass"]), Path(files["labels"]), corpus, log=lambda *_: None)

    train.main(["--kind", "macvae", "--name", "babel", "--runs", str(tmp_path / "runs"), "--corpus", str(corpus),
                "--minutes", "10", "--max-steps", "2", "--batch-size", "4", "--val-windows", "8", "--scaled",
                "--val-every", "0", "--log-every", "0", *TINY])
    out = capsys.readouterr().out
    assert "JOINT-POSITION terms" in out  # no --smplh: the log says the loss fell back to joints
    ckpt = tmp_path / "runs" / "babel" / "ckpt.pt"
    state = read_checkpoint(str(ckpt))
    assert state["step"] == 2 and state["data"]["loss_body"] == "joints"
    log = [json.loads(x) for x in (tmp_path / "runs" / "babel" / "log.txt").read_text().splitlines()]
    assert log[0]["event"] == "start" and log[0]["device"] == "cpu" and log[0]["world_size"] == 1
    rates = [r["windows_per_s"] for r in log if "windows_per_s" in r]
    assert len(rates) == 2 and all(x > 0 for x in rates)  # the log reports windows per second

    folder = tmp_path / "site" / "models" / "babel"
    babel_bundle.main(["--macvae", str(ckpt), "--corpus", str(corpus), "--out", str(folder), "--plain"])
    m = json.loads((folder / "manifest.json").read_text())
    assert m["body"] is None and m["styles"] == [] and m["id"] == "multiact-babel"
    assert m["labels"] == sorted(babel_synthetic.OVER_TWENTY)
    assert m["babel_label_ids"] == {k: babel_synthetic.LABELS[k] for k in m["labels"]}
    pairs = {f"{p['prev']}|{p['next']}": p["count"] for p in m["pairs_seen"]}
    assert pairs == state["data"]["pairs"] and sum(pairs.values()) == state["data"]["train_examples"]
    assert [e["kind"] for e in m["models"]] == ["macvae"]

    npx = shutil.which("npx")
    assert npx and (REPO / "node_modules" / ".bin" / "vitest").exists(), "the page check needs node_modules"
    env = {**os.environ, "MULTIACT_MODEL_DIR": str(folder), "MULTIACT_EXPECT_BODY_NULL": "1"}
    r = subprocess.run([npx, "vitest", "run", "tests/unit/core/modelFolder.test.ts"], cwd=REPO, env=env,
                       capture_output=True, text=True, timeout=900)  # generous: a loaded shared CI machine
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "2 passed" in r.stdout
