import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from export.evaluation.baselines import actor_interp, align_to, interp_rollout, interpolate
from export.geometry import frame as frame_mod
from export.geometry import rotations as rot


def _frames(n: int, yaw0: float, seed: int, start=(0.0, 0.0, 0.9)) -> np.ndarray:
    g = torch.Generator().manual_seed(seed)
    r = rot.axis_angle_to_matrix(0.4 * torch.randn(n, 52, 3, generator=g, dtype=torch.float64))
    tilt = rot.rot_x(torch.tensor(math.pi / 2 + 0.1, dtype=torch.float64))  # upright, slightly leaning
    yaw = rot.rot_z(yaw0 + 0.02 * torch.arange(n, dtype=torch.float64))
    r[:, 0] = yaw @ tilt
    trans = torch.tensor(start, dtype=torch.float64) + 0.05 * torch.arange(n, dtype=torch.float64)[:, None] * \
        torch.tensor([1.0, 0.5, 0.0], dtype=torch.float64)
    return frame_mod.pack(r, trans).numpy()


class FakeActor(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.config = SimpleNamespace(window=120, latent=4)

    def generate(self, action, style, length, z):
        out = torch.zeros(len(action), 120, 315)
        for i, a in enumerate(action.tolist()):
            n = int(length[i])
            out[i, :n] = torch.from_numpy(_frames(n, 0.7 * a, seed=100 * a + i, start=(0.3 * a, 0.0, 0.9)))
        return out


def test_interpolation_slerps_rotations_and_lerps_translation():
    a = frame_mod.pack(torch.eye(3, dtype=torch.float64).expand(52, 3, 3), torch.zeros(3, dtype=torch.float64))
    r = rot.rot_z(torch.tensor(1.0, dtype=torch.float64)).expand(52, 3, 3)
    b = frame_mod.pack(r, torch.tensor([1.0, 2.0, 0.5], dtype=torch.float64))
    mid = interpolate(a.numpy(), b.numpy(), 4)  # t = 0.2 .. 0.8
    assert mid.shape == (4, 315)
    rots, trans = frame_mod.unpack(torch.from_numpy(mid).double())
    for i in range(4):
        t = (i + 1) / 5
        np.testing.assert_allclose(rots[i, 17].numpy(), rot.rot_z(torch.tensor(t, dtype=torch.float64)).numpy(), atol=1e-5)
        np.testing.assert_allclose(trans[i].numpy(), t * np.array([1.0, 2.0, 0.5]), atol=1e-6)
    assert interpolate(a.numpy(), b.numpy(), 0).shape == (0, 315)
    with pytest.raises(ValueError, match="baselines.interpolate"):
        interpolate(a.numpy()[:300], b.numpy(), 3)


def test_align_matches_yaw_and_ground_position_and_keeps_the_motion_rigid():
    prev = _frames(10, 0.4, seed=1, start=(3.0, -2.0, 0.9))
    nxt = _frames(20, -1.5, seed=2, start=(0.0, 0.0, 0.95))
    al = align_to(prev[-1], nxt)
    yaw = lambda f: float(rot.yaw_zyx(frame_mod.global_rotation(torch.from_numpy(f).double())))
    assert yaw(al[0]) == pytest.approx(yaw(prev[-1]), abs=1e-5)
    np.testing.assert_allclose(al[0, 312:314], prev[-1, 312:314], atol=1e-5)
    np.testing.assert_allclose(al[:, 314], nxt[:, 314], atol=1e-6)  # heights as generated
    np.testing.assert_allclose(al[:, 6:312], nxt[:, 6:312], atol=1e-6)  # joint rotations untouched
    step = lambda f: np.linalg.norm(np.diff(f[:, 312:315], axis=0), axis=1)
    np.testing.assert_allclose(step(al), step(nxt), atol=1e-5)
    # pitch/roll of the global orientation are kept: the body's up axis keeps its tilt from Z
    up = lambda f: frame_mod.global_rotation(torch.from_numpy(f).double())[..., 2, 1].numpy()
    np.testing.assert_allclose(up(al), up(nxt), atol=1e-5)


@pytest.mark.parametrize("aligned", [False, True])
def test_actor_interp_joins_the_two_actor_motions(aligned):
    out = actor_interp(FakeActor(), [0, 1], [2, 2], [30, 25], [6, 4], [40, 35], 0, torch.Generator(), aligned)
    assert len(out) == 2
    for (sp, t, sc), lp, lt, lc in zip(out, [30, 25], [6, 4], [40, 35]):
        assert sp.shape == (lp, 315) and t.shape == (lt, 315) and sc.shape == (lc, 315)
        full = np.concatenate([sp, t, sc])[:, 312:315]
        if aligned:
            np.testing.assert_allclose(sc[0, 312:314], sp[-1, 312:314], atol=1e-5)
        # the interpolated root moves in equal steps from S_p's end to S_c's start
        seg = full[lp - 1: lp + lt + 1]
        np.testing.assert_allclose(np.diff(seg, axis=0), np.broadcast_to((seg[-1] - seg[0]) / (lt + 1), (lt + 1, 3)),
                                   atol=1e-5)
    raw = FakeActor().generate(torch.tensor([2]), torch.tensor([0]), torch.tensor([40]), torch.zeros(1, 4))[0, :40]
    if not aligned:
        np.testing.assert_allclose(out[0][2], raw.numpy(), atol=1e-6)  # placed as generated


def test_interp_rollout_spans():
    labels = np.array([[0, 1, 2, 1]])
    out = interp_rollout(FakeActor(), labels, np.array([3, 5, 7]), np.array([20, 30, 25]), torch.Generator(),
                         aligned=True)
    m = out[0]
    assert [s.label for s in m.steps] == [0, 1, 2, 1]
    assert m.frames.shape[0] == m.steps[-1].end == 20 + 5 + 30 + 7 + 25 + 5 + 30
    for k in range(1, 4):
        s = m.steps[k]
        np.testing.assert_allclose(m.frames[s.action_start, 312:314], m.frames[s.trans_start - 1, 312:314], atol=1e-5)
