"""The report is generated from a built corpus (the tiny synthetic one of test_corpus_data)."""

import json

from export.data.corpus_report import write_reports
from export.tests.data.test_corpus_data import tiny  # noqa: F401  (the fixture)


def test_report_counts_match_the_corpus(tiny, tmp_path):  # noqa: F811
    _, out, _ = tiny
    r = write_reports(out, tmp_path, {"build_s": 1.0})
    wins = json.loads((out / "windows.json").read_text())
    assert r["windows"]["total"] == len(wins)
    assert sum(sum(v.values()) for v in r["windows"]["per_pair"].values()) == len(wins)
    assert ["stand", "bow"] in r["pairs_seen_real"]
    assert r["splits"]["leakage_check"]["clips_in_several_splits"] == 0
    assert r["continuity"]["joined"] == 1
    md = (tmp_path / "corpus.md").read_text()
    assert "stand -> bow" in md and "arXiv:2306.08861" in md and "CC BY-NC 4.0" in md
