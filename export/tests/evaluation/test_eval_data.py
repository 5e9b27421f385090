import numpy as np
import pytest
import torch

from export.evaluation.eval_data import EvalData, Windows
from export.geometry import frame as frame_mod
from export.geometry import kinematics
from export.geometry import rotations as rot
from export.geometry.skeleton import PARENTS


def _data(windows=None, segs=None) -> EvalData:
    g = np.random.default_rng(0)
    rest = np.cumsum(g.normal(0, 0.1, size=(52, 3)), axis=0).astype(np.float32)
    return EvalData(["a", "b", "c"], rest, list(PARENTS), windows or {}, segs or {}, {})


def _frames(n: int, seed: int) -> np.ndarray:
    g = torch.Generator().manual_seed(seed)
    r = rot.axis_angle_to_matrix(0.5 * torch.randn(n, 52, 3, generator=g))
    return frame_mod.pack(r, torch.randn(n, 3, generator=g)).numpy()


def test_joints_match_forward_kinematics_and_pad_with_zeros():
    d = _data()
    motions = [_frames(7, 0), _frames(3, 1)]
    j, ln = d.joints(motions)
    assert j.shape == (2, 7, 22, 3) and ln.tolist() == [7, 3]
    for m, jj, n in zip(motions, j, ln):
        _, p = kinematics.forward_kinematics_frames(torch.from_numpy(m), torch.from_numpy(d.rest_joints), PARENTS)
        np.testing.assert_allclose(jj[:n], p[:, :22].numpy(), atol=1e-5)
        assert np.all(jj[n:] == 0)
    j2, ln2 = d.joints(motions, max_len=4)
    assert j2.shape[1] == 4 and ln2.tolist() == [4, 3]
    each = d.joints_each(motions)  # the same joints, one unpadded array per motion
    assert [e.shape for e in each] == [(7, 22, 3), (3, 22, 3)]
    for e, jj, n in zip(each, j, ln):
        np.testing.assert_array_equal(e, jj[:n])


def test_windows_parts_and_mean_lengths():
    f = np.zeros((3, 120, 315), np.float32)
    f[:, :, 0] = np.arange(120)[None]  # frame index as a marker
    w = Windows(f, np.array([10, 20, 5]), np.array([4, 0, 6]), np.array([30, 40, 50]),
                np.array([0, 1, 2]), np.array([1, 1, 2]), np.zeros(3, np.int64))
    assert w.part(0, "trans")[:, 0].tolist() == [10, 11, 12, 13]
    assert w.part(1, "trans").shape == (0, 315)
    assert w.part(2, "curr")[0, 0] == 11 and len(w.part(2, "curr")) == 50
    d = _data({"test": w})
    tl, al = d.mean_lengths("test")
    assert tl.tolist() == [3, 2, 6]  # label 0 never S_c: overall means
    assert al.tolist() == [40, 35, 50]
    with pytest.raises(ValueError, match="l_p"):
        Windows(f, np.array([100, 1, 1]), np.array([4, 0, 6]), np.array([30, 4, 5]),
                np.zeros(3, np.int64), np.zeros(3, np.int64), np.zeros(3, np.int64))


def test_segments_include_mirrored_copies_only_when_asked():
    segs = {("train", False): [_frames(5, 2)], ("train", True): [_frames(6, 3)]}
    d = _data(segs=segs)
    d.segment_labels.update({("train", False): np.array([1]), ("train", True): np.array([2])})
    assert d.segments("train").labels.tolist() == [1]
    assert d.segments("train", mirrored=True).labels.tolist() == [1, 2]
    with pytest.raises(KeyError, match="no 'test' segments"):
        d.segments("test")
