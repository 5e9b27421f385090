import numpy as np
import pytest

from export.data.bvh import BvhError, bvh_fk, end_site_positions, parse_bvh
from export.paths import DATA

# Root: 6 channels in YXZ rotation order; "a": 3 rotation channels ZXY; "b": XYZ order + End Site.
TINY = """HIERARCHY
ROOT hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT a
  {
    OFFSET 0 1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT b
    {
      OFFSET 1 0 0
      CHANNELS 3 Xrotation Yrotation Zrotation
      End Site
      {
        OFFSET 0 0 2
      }
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.0333333
0 0 0 0 0 0 0 0 0 0 0 0
1 2 3 90 0 0 90 0 0 0 0 0
0 0 0 0 0 0 0 0 0 90 90 0
"""


def test_structure():
    b = parse_bvh(TINY, "tiny")
    assert b.names == ["hips", "a", "b"]
    assert list(b.parents) == [-1, 0, 1]
    assert [len(c) for c in b.channels] == [6, 3, 3]
    assert b.motion.shape == (3, 12)
    assert b.fps == pytest.approx(30.0, rel=1e-5)
    np.testing.assert_allclose(b.end_sites[2], [0, 0, 2])


def test_fk_hand_checked():
    b = parse_bvh(TINY, "tiny")
    pos, rot = bvh_fk(b)
    ends = end_site_positions(b, pos, rot)
    # frame 0: rest offsets
    np.testing.assert_allclose(pos[0], [[0, 0, 0], [0, 1, 0], [1, 1, 0]], atol=1e-12)
    # frame 1: root at (1,2,3) turned 90 deg about y; a turned 90 deg about z so b's offset x -> y
    np.testing.assert_allclose(pos[1], [[1, 2, 3], [1, 3, 3], [1, 4, 3]], atol=1e-12)
    # frame 2: b = Rx(90) Ry(90): the end site offset z -> x (the reverse order would give -y)
    np.testing.assert_allclose(ends[2][2], [3, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rot[2, 2] @ rot[2, 2].T, np.eye(3), atol=1e-12)


def test_position_channel_replaces_offset():
    text = TINY.replace("OFFSET 0 0 0\n  CHANNELS 6", "OFFSET 5 5 5\n  CHANNELS 6")
    pos, _ = bvh_fk(parse_bvh(text))
    np.testing.assert_allclose(pos[1, 0], [1, 2, 3])


@pytest.mark.parametrize(
    "bad, msg",
    [
        (TINY.replace("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"), "CHANNELS says 4"),
        (TINY.replace("Frames: 3", "Frames: 4"), "expected 4 frames"),
        (TINY.replace("Xrotation Yrotation Zrotation", "Xrotation Wrotation Zrotation"), "Wrotation"),
        (TINY.replace("90 90 0\n", "90 nan 0\n"), "non-finite"),
        (TINY.replace("MOTION", "MOTON"), "expected MOTION"),
        ("", "no HIERARCHY"),
    ],
)
def test_errors_name_source(bad, msg):
    with pytest.raises(BvhError, match=msg) as e:
        parse_bvh(bad, "clip.bvh")
    assert "clip.bvh" in str(e.value)


def test_first_real_clip_if_the_data_is_here():
    import tarfile

    arch = DATA / "Bandai-Namco-Research-Motiondataset-1.tar.xz"
    if not arch.exists():
        pytest.skip(f"no Bandai-Namco archive at {arch}")
    with tarfile.open(arch, "r:xz") as tar:
        m = next(m for m in tar if m.name.endswith(".bvh"))
        b = parse_bvh(tar.extractfile(m).read().decode(), m.name)
    assert len(b.names) == 22 and b.names[1] == "Hips"
    assert all(len(c) == 6 for c in b.channels)
    assert b.fps == pytest.approx(30.0, rel=1e-4)
    pos, _ = bvh_fk(b)
    toes = pos[:, b.index("Toes_L"), 1]
    assert 0.0 < np.percentile(toes, 5) < 10.0  # Y up, cm: the toes walk just above the floor
