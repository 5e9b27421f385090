"""End to end on tiny synthetic archives: build a corpus with export.data.corpus, read it with corpus_data.

The archives mimic the Bandai-Namco layout (22-joint skeleton, 6 channels ZXY, Y up, cm, 30 fps,
.json labels beside each .bvh, cfg/*.txt); the body is a tiny body.bin written here.
"""

import io
import json
import tarfile

import numpy as np
import pytest

from export.body.asset import BodyAsset, write_body
from export.data import corpus
from export.data.corpus_data import CorpusError, load_corpus
from export.geometry.skeleton import JOINT_NAMES, PARENTS
from export.tests.data.rest_skeleton import symmetric_rest

# name, parent, offset (cm) of a T-pose rig (legs down, arms along +-x, facing +Z)
RIG = [("joint_Root", None, (0, 0, 0)), ("Hips", "joint_Root", (0, 90, 0)), ("Spine", "Hips", (0, 10, 0)),
       ("Chest", "Spine", (0, 15, 0)), ("Neck", "Chest", (0, 25, 0)), ("Head", "Neck", (0, 10, 0)),
       ("Shoulder_L", "Chest", (5, 20, 0)), ("UpperArm_L", "Shoulder_L", (12, 0, 0)),
       ("LowerArm_L", "UpperArm_L", (25, 0, 0)), ("Hand_L", "LowerArm_L", (23, 0, 0)),
       ("Shoulder_R", "Chest", (-5, 20, 0)), ("UpperArm_R", "Shoulder_R", (-12, 0, 0)),
       ("LowerArm_R", "UpperArm_R", (-25, 0, 0)), ("Hand_R", "LowerArm_R", (-23, 0, 0)),
       ("UpperLeg_L", "Hips", (9, -5, 0)), ("LowerLeg_L", "UpperLeg_L", (0, -40, 0)),
       ("Foot_L", "LowerLeg_L", (0, -40, 0)), ("Toes_L", "Foot_L", (0, -4, 12)),
       ("UpperLeg_R", "Hips", (-9, -5, 0)), ("LowerLeg_R", "UpperLeg_R", (0, -40, 0)),
       ("Foot_R", "LowerLeg_R", (0, -40, 0)), ("Toes_R", "Foot_R", (0, -4, 12))]
NAMES = [r[0] for r in RIG]
LEAVES = {"Head", "Hand_L", "Hand_R", "Toes_L", "Toes_R"}


def _hierarchy() -> str:
    kids = {n: [r[0] for r in RIG if r[1] == n] for n in NAMES}
    out = ["HIERARCHY"]

    def emit(n, depth):
        pad = "  " * depth
        off = dict((r[0], r[2]) for r in RIG)[n]
        out.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {n}")
        out.append(pad + "{")
        out.append(f"{pad}  OFFSET {off[0]} {off[1]} {off[2]}")
        out.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation")
        for k in kids[n]:
            emit(k, depth + 1)
        if n in LEAVES:
            out.extend([pad + "  End Site", pad + "  {", pad + "    OFFSET 0 0 0", pad + "  }"])
        out.append(pad + "}")

    emit("joint_Root", 0)
    return "\n".join(out)


def _bvh(rot: dict, root: np.ndarray) -> str:
    """rot: joint -> (F, 3) ZXY degrees; root: (F, 3) Hips position cm."""
    f = root.shape[0]
    off = dict((r[0], r[2]) for r in RIG)
    cols = []
    for n in NAMES:
        pos = root if n == "Hips" else np.broadcast_to(np.array(off[n], float), (f, 3))
        cols += [pos, rot.get(n, np.zeros((f, 3)))]
    data = np.concatenate(cols, 1)  # (F, 132)
    lines = [" ".join(f"{v:.5f}" for v in row) for row in data]
    return _hierarchy() + f"\nMOTION\nFrames: {f}\nFrame Time: 0.0333333\n" + "\n".join(lines) + "\n"


def _gesture(f=100, still=30, shift=(0.0, 0.0, 0.0)):
    """Still (arms down), then knees and elbows bend and straighten, the left arm rises, then still (30 fps)."""
    t = np.zeros(f)
    move = np.arange(still, f - still)
    t[move] = np.sin(np.pi * (move - still) / (f - 2 * still)) ** 2
    z = np.zeros(f)
    rot = {"LowerLeg_L": np.stack([z, 50 * t, z], 1), "LowerLeg_R": np.stack([z, 40 * t, z], 1),
           "LowerArm_L": np.stack([z, z, -80 * t], 1), "LowerArm_R": np.stack([z, z, 70 * t], 1),
           "UpperArm_L": np.stack([-80 + 60 * t, z, z], 1), "UpperArm_R": np.stack([80 + 0 * t, z, z], 1),
           "Spine": np.stack([z, 20 * t, z], 1)}  # arms hang down (Z -+80 deg) at rest
    root = np.stack([z, 90 - 10 * t, z], 1) + np.array(shift)
    return _bvh(rot, root)


def _walk(f=60, start=0.0):
    ph = np.arange(f) / 30.0 * 2 * np.pi
    z = np.zeros(f)
    rot = {"UpperLeg_L": np.stack([z, 25 * np.sin(ph), z], 1), "UpperLeg_R": np.stack([z, -25 * np.sin(ph), z], 1),
           "LowerLeg_L": np.stack([z, 20 + 20 * np.sin(ph), z], 1), "LowerLeg_R": np.stack([z, 20 - 20 * np.sin(ph), z], 1)}
    root = np.stack([z, 88 + 0 * z, start + 4.0 * np.arange(f)], 1)  # 1.2 m/s along +Z
    return _bvh(rot, root)


def _archive(path, ds, clips: dict[str, str], contents, styles):
    top = f"Bandai-Namco-Research-Motiondataset-{ds}"
    with tarfile.open(path, "w:xz") as tar:
        def add(name, text):
            raw = text.encode()
            info = tarfile.TarInfo(f"{top}/{name}")
            info.size = len(raw)
            tar.addfile(info, io.BytesIO(raw))
        add("cfg/content_label.txt", "\n".join(f"dataset-{ds}_{c}" for c in contents) + "\n")
        add("cfg/style_label.txt", "\n".join(f"dataset-{ds}_{s}" for s in styles) + "\n")
        for stem, text in clips.items():
            _, content, style, _ = stem.split("_")
            add(f"data/{stem}.bvh", text)
            add(f"data/{stem}.json", json.dumps({"content": contents.index(content), "style": styles.index(style)}))


def _body(path):
    rest = symmetric_rest({
        "left_hip": (0.09, -0.05, 0), "spine1": (0, 0.1, 0), "left_knee": (0.09, -0.45, 0),
        "spine2": (0, 0.25, 0), "left_ankle": (0.09, -0.85, 0), "spine3": (0, 0.35, 0),
        "left_foot": (0.09, -0.89, 0.12), "neck": (0, 0.5, 0), "left_collar": (0.05, 0.45, 0),
        "head": (0, 0.6, 0), "left_shoulder": (0.17, 0.45, 0), "left_elbow": (0.42, 0.45, 0),
        "left_wrist": (0.65, 0.45, 0)}, finger_x=0.7)
    verts = np.concatenate([rest, rest + [0, -0.05, 0]]).astype(np.float32)  # (104, 3); soles at y = -0.9
    n = verts.shape[0]
    idx = np.zeros((n, 4), np.uint16)
    idx[:, 0] = np.arange(n) % 52
    w = np.zeros((n, 4), np.float32)
    w[:, 0] = 1
    normals = np.tile(np.array([0, 1, 0], np.float32), (n, 1))
    write_body(path, BodyAsset(JOINT_NAMES, PARENTS, rest.astype(np.float32), verts, normals,
                               np.array([[0, 1, 2]], np.uint32), idx, w,
                               header={"name": "test-body", "source": {}, "license": "CC0-1.0", "notice": ""}))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("bn")
    data = root / "data"
    data.mkdir()
    _archive(data / corpus.ARCHIVES[1], 1, {
        "dataset-1_bow_normal_001": _gesture(),
        "dataset-1_walk_normal_001": _walk(),
    }, ["walk", "bow"], ["normal"])
    _archive(data / corpus.ARCHIVES[2], 2, {
        "dataset-2_raise-up-left-hand_normal_001": _gesture(),
        "dataset-2_raise-up-left-hand_normal_002": _gesture(),
        "dataset-2_raise-up-left-hand_normal_003": _gesture(shift=(60.0, 0.0, 0.0)),  # a jump: not joined
        "dataset-2_walk_normal_001": _walk(),
        "dataset-2_walk_normal_002": _walk(start=300.0),
    }, ["walk", "raise-up-left-hand"], ["normal", "active"])
    _body(root / "body.bin")
    out = root / "corpus"
    summary = corpus.build(data, out, root / "body.bin", None)
    return root, out, summary


def test_takes_join_only_continuous_clips(tiny):
    _, out, _ = tiny
    c = load_corpus(out)
    real = [s for s in c.sequences if not s["mirrored"]]
    clips = sorted(tuple(s["clips"]) for s in real)
    assert ("dataset-2_raise-up-left-hand_normal_001", "dataset-2_raise-up-left-hand_normal_002") in clips
    assert ("dataset-2_raise-up-left-hand_normal_003",) in clips
    assert ("dataset-2_walk_normal_002",) in clips  # walks are separate passes
    joined = next(s for s in real if len(s["clips"]) == 2)
    assert len(joined["junctions"]) == 1 and joined["junctions"][0]["root_cm"] < 0.01
    # stand at the end of 001 and the start of 002 merged into one segment across the junction
    labels = [x["label"] for x in joined["segments"]]
    assert labels == ["stand", "raise-up-left-hand", "stand", "raise-up-left-hand", "stand"]
    assert len(c.sequences) == 2 * len(real)


def test_windows_have_the_documented_shape(tiny):
    _, out, _ = tiny
    c = load_corpus(out)
    assert c.labels == sorted(["walk", "bow", "raise-up-left-hand", "raise-up-right-hand", "stand"])
    assert c.styles == ["normal"]  # styles that occur in the data
    assert len(c.windows) > 0
    for w in c.iter_windows():
        assert w.motion.shape == (w.len_p + w.len_t + w.len_c, 315) and w.motion.dtype == np.float32
        assert w.len_p >= 4 and w.motion.shape[0] <= 120
        assert w.label_p != w.label_c
    pairs = c.pairs(split=None, mirrored=False)
    assert pairs[("stand", "bow")] >= 1 and pairs[("bow", "stand")] >= 1
    assert ("stand", "walk") not in pairs and ("walk", "stand") not in pairs
    mirrored = c.pairs(split=None, mirrored=True)
    assert ("stand", "raise-up-right-hand") in mirrored and ("stand", "raise-up-left-hand") not in mirrored
    # the window's frames are rows of motion.npy inside its sequence
    w = c.windows[0]
    s = c.sequences[w["seq"]]
    np.testing.assert_array_equal(c.window(0).motion[0], c.motion[s["start"] + w["start"]])


def test_motion_is_grounded_and_mirrors_follow_their_split(tiny):
    _, out, _ = tiny
    c = load_corpus(out)
    by_name = {s["name"]: s for s in c.sequences}
    for s in c.sequences:
        if s["mirrored"]:
            assert by_name[s["name"][:-2]]["split"] == s["split"]
    m = c.sequence_motion(0)
    assert np.all(np.isfinite(m))
    # standing body at the start of the bow: pelvis about one leg + sole height above the ground
    bow = next(s for s in c.sequences if s["content"] == "bow" and not s["mirrored"])
    z = c.sequence_motion(bow["id"])[0, 314]
    assert 0.8 < z < 1.0


def test_segments_and_crop(tiny):
    _, out, _ = tiny
    c = load_corpus(out)
    segs = list(c.iter_segments(mirrored=False, max_len=8))
    assert segs and all(s.motion.shape[0] <= 8 for s in segs)
    assert {c.labels[s.label] for s in segs} >= {"stand", "bow", "walk"}
    with pytest.raises(CorpusError, match="split"):
        c.window_indices("training")


def test_build_is_deterministic_and_independent_of_jobs(tiny, tmp_path):
    root, out, _ = tiny  # built in this process; again with two worker processes
    again = tmp_path / "again"
    corpus.build(root / "data", again, root / "body.bin", None, jobs=2)
    for f in sorted(out.iterdir()):
        assert (again / f.name).read_bytes() == f.read_bytes(), f.name


def test_missing_corpus_is_a_clear_error(tmp_path):
    with pytest.raises(CorpusError, match="motion.npy"):
        load_corpus(tmp_path)
