"""The committed shared test vectors equal a fresh regeneration and follow docs/contracts.md keys."""

import json

import numpy as np
import pytest

from export.onnx import fixtures

KEYS = {
    "rotations": {"n", "axis_angle", "matrix", "quat", "rot6d", "euler_zyx", "rot6d_raw", "rot6d_raw_matrix"},
    "canonicalize": {"frames", "anchor", "face_front", "zero"},
    "fk_skin": {"body_sha256", "frames", "joints", "vertex_ids", "vertices"},
}


def _same(a, b, path="$"):
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            _same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, float)):
        np.testing.assert_allclose(np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64),
                                   rtol=0, atol=1e-12, err_msg=path)
    else:
        assert a == b, path


@pytest.mark.parametrize("name", ["rotations", "canonicalize", "fk_skin"])
def test_committed_fixture_equals_regeneration(name):
    path = fixtures.FIXTURE_DIR / f"{name}.json"
    assert path.exists(), f"{path} missing: run python -m export fixtures"
    committed = json.loads(path.read_text())
    assert set(committed) == KEYS[name]
    _same(fixtures.build(name), committed)


def test_fixture_shapes():
    rot = json.loads((fixtures.FIXTURE_DIR / "rotations.json").read_text())
    n = rot["n"]
    assert n == 64
    for key, width in [("axis_angle", 3), ("matrix", 9), ("quat", 4), ("rot6d", 6), ("euler_zyx", 3),
                       ("rot6d_raw", 6), ("rot6d_raw_matrix", 9)]:
        assert np.asarray(rot[key]).shape == (n, width), key
    angles = np.linalg.norm(np.asarray(rot["axis_angle"]), axis=1)
    assert angles.min() < 1e-9 and angles.max() > np.pi - 1e-5  # edge cases present
    can = json.loads((fixtures.FIXTURE_DIR / "canonicalize.json").read_text())
    t = len(can["frames"])
    assert np.asarray(can["frames"]).shape == (t, 315) and 0 <= can["anchor"] < t
    for key in ("face_front", "zero"):
        assert np.asarray(can[key]["C"]).shape == (9,)
        assert np.asarray(can[key]["frames"]).shape == (t, 315)


def test_fk_skin_matches_committed_body():
    import hashlib
    fk = json.loads((fixtures.FIXTURE_DIR / "fk_skin.json").read_text())
    assert fk["body_sha256"] == hashlib.sha256(fixtures.BODY_PATH.read_bytes()).hexdigest()
    k, m = len(fk["frames"]), len(fk["vertex_ids"])
    assert np.asarray(fk["joints"]).shape == (k, 52, 3) and np.asarray(fk["vertices"]).shape == (k, m, 3)
