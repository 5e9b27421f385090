"""Losses: exact values on constructed motions, masking, KL closed form, weights."""

import numpy as np
import pytest
import torch

from export.geometry import frame as frame_mod
from export.geometry.skeleton import PARENTS
from export.training import losses


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def tiny_body(n=300, seed=0):
    rng = np.random.default_rng(seed)
    rest = rng.normal(size=(52, 3)) * 0.2
    rest[0] = 0
    pos = rng.normal(size=(n, 3)) * 0.5
    idx = rng.integers(0, 52, size=(n, 4))
    w = rng.random((n, 4))
    w /= w.sum(1, keepdims=True)
    return losses.BodyVertices(rest, PARENTS, pos, idx, w, count=64)


def rest_motion(b, l):
    return frame_mod.identity_frames((b, l)).clone()


def test_vertex_and_pose_exact_for_translation_offset():
    body = tiny_body()
    t = rest_motion(2, 10)
    p = t.clone()
    p[..., 312] += 0.3
    valid = torch.ones(2, 10, dtype=torch.bool)
    out = losses.motion_losses(p, t, valid, body)
    assert out["vertex"].item() == pytest.approx(0.1, abs=1e-6)    # 0.3 on one of 3 axes
    assert out["pose"].item() == pytest.approx(0.3 / 315, abs=1e-7)
    assert out["accel"].item() == pytest.approx(0.0, abs=1e-10)
    same = losses.motion_losses(t, t, valid, body)
    assert same["vertex"].item() == 0 and same["pose"].item() == 0


def test_invalid_frames_do_not_count():
    body = tiny_body()
    t = rest_motion(1, 10)
    p = t.clone()
    p[0, 6:, 312:] += 5.0
    valid = torch.arange(10)[None] < 6
    out = losses.motion_losses(p, t, valid, body)
    assert out["vertex"].item() == 0 and out["pose"].item() == 0 and out["accel"].item() == 0
    out2 = losses.motion_losses(p, t, torch.arange(10)[None] < 7, body)
    assert out2["vertex"].item() > 0


def test_accel_is_squared_second_difference():
    body = tiny_body()
    l, a = 12, 0.02
    p = rest_motion(1, l)
    tt = torch.arange(l, dtype=torch.float32)
    p[0, :, 313] = 0.5 * a * tt ** 2   # every vertex has second difference a along y
    valid = torch.ones(1, l, dtype=torch.bool)
    out = losses.motion_losses(p, p.clone(), valid, body)
    assert out["accel"].item() == pytest.approx(a ** 2, rel=1e-3)
    lin = rest_motion(1, l)
    lin[0, :, 313] = 0.1 * tt
    assert losses.motion_losses(lin, lin, valid, body)["accel"].item() == pytest.approx(0, abs=1e-9)
    # a jump at the seam with the context is penalised
    ctx = rest_motion(1, 2)
    ctx[..., 313] = -1.0
    assert losses.motion_losses(lin, lin, valid, body, context=ctx)["accel"].item() > 0.01


def test_vertices_follow_fk_for_rest_pose():
    body = tiny_body()
    f = rest_motion(1, 1)
    f[..., 312:] = torch.tensor([1.0, 2.0, 3.0])
    v = body(f)[0, 0]
    assert torch.allclose(v, body.positions + torch.tensor([1.0, 2.0, 3.0]), atol=1e-5)


def test_kl_closed_form():
    z = torch.zeros(4, 2, 8)
    assert losses.kl_divergence(z, z, z, z).item() == pytest.approx(0.0)
    # KL(N(1, 1) || N(0, 1)) = 0.5 per dim; 2 latents x 8 dims
    assert losses.kl_divergence(z + 1, z, z, z).item() == pytest.approx(8.0)
    # KL(N(0, e) || N(0, 1)) = 0.5 (e - 1 - 1) per dim
    assert losses.kl_divergence(z, z + 1, z, z).item() == pytest.approx(16 * 0.5 * (np.e - 2), rel=1e-5)


def test_total_uses_weights_and_rejects_unknown_terms():
    terms = {k: torch.tensor(1.0) for k in ("vertex", "pose", "accel", "kl")}
    assert losses.total(terms).item() == pytest.approx(3.0 + 1e-5)
    w = losses.LossWeights(vertex=2.0, pose=0.0, accel=0.0, kl=0.0)
    assert losses.total(terms, w).item() == pytest.approx(2.0)
    with pytest.raises(ValueError, match="losses.total"):
        losses.total({"jerk": torch.tensor(1.0)})


def test_vertex_subset_spreads_and_validates():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(1000, 3))
    ids = losses.vertex_subset(v, 50)
    assert len(set(ids.tolist())) == 50 and np.array_equal(ids, losses.vertex_subset(v, 50))
    with pytest.raises(ValueError, match="losses.vertex_subset"):
        losses.vertex_subset(v, 0)


def test_bad_shapes():
    body = tiny_body()
    t = rest_motion(1, 5)
    with pytest.raises(ValueError, match="losses.motion_losses"):
        losses.motion_losses(t, t[:, :4], torch.ones(1, 5, dtype=torch.bool), body)
    with pytest.raises(ValueError, match="losses.motion_losses: valid"):
        losses.motion_losses(t, t, torch.ones(1, 5), body)


def walking_motion(b, l, speed):
    """Rest body translating along +x at `speed` m/s (every joint, the feet included, moves)."""
    f = rest_motion(b, l)
    f[..., 312] = torch.arange(l, dtype=f.dtype) * speed / losses.FPS
    return f


def test_foot_loss_zero_when_planted_feet_stay_and_speed_when_they_slide():
    body = tiny_body()
    still = rest_motion(2, 20)
    valid = torch.ones(2, 20, dtype=torch.bool)
    t = losses.motion_losses(still, still, valid, body, foot_contact=True)
    assert float(t["foot"]) == 0.0
    slide = walking_motion(2, 20, 1.0)  # predicted feet glide at 1 m/s where the real ones are planted
    t = losses.motion_losses(slide, still, valid, body, foot_contact=True)
    assert float(t["foot"]) == pytest.approx(1.0, rel=1e-4)
    # a real foot moving faster than CONTACT_SPEED is not planted: nothing to penalize
    fast = walking_motion(2, 20, 2.0)
    assert float(losses.motion_losses(still, fast, valid, body, foot_contact=True)["foot"]) == 0.0


def test_accel_ms2_matches_the_real_acceleration_and_prices_a_pop():
    body = tiny_body()
    valid = torch.ones(1, 30, dtype=torch.bool)
    walk = walking_motion(1, 30, 1.0)
    t = losses.motion_losses(walk, walk, valid, body, accel_matched=True)
    assert "accel" not in t and float(t["accel_ms2"]) < 1e-6  # constant velocity is not penalized
    pop = walk.clone()
    pop[:, 15:, 312] += 0.035  # a 3.5 cm one-frame pop
    a = float(losses.motion_losses(pop, walk, valid, body, accel_matched=True)["accel_ms2"])
    # two second differences of 0.035 m x 400 = 14 m/s^2, averaged over the 28 frames
    assert a == pytest.approx(2 * 14.0 / 28, rel=1e-3)


def test_seam_loss_prices_a_pop_and_a_freeze_after_the_seam():
    body = tiny_body()
    walk = walking_motion(1, 10, 1.0)
    last_prev = walk[:, 0]
    target = walk[:, 1:]
    valid = torch.ones(1, 9, dtype=torch.bool)
    assert float(losses.seam_loss(target, target, last_prev, valid, body)) < 1e-7
    frozen = last_prev[:, None].expand(1, 9, 315).clone()  # the body stops at the seam
    popped = target.clone()
    popped[..., 312] += 0.035
    f, p = (float(losses.seam_loss(x, target, last_prev, valid, body)) for x in (frozen, popped))
    # L1 per axis (x only moves, so / 3): the pop's position error on every frame, its velocity on frame 0
    assert p == pytest.approx(0.035 / 3 + 0.035 * losses.FPS / (3 * losses.SEAM_FRAMES) / losses.SEAM_VEL_SCALE, rel=1e-3)
    # the freeze: 5 cm more missing each frame and 1 m/s of missing velocity on every frame
    assert f == pytest.approx((0.05 + 0.10 + 0.15 + 0.20) / 4 / 3 + 1.0 / 3 / losses.SEAM_VEL_SCALE, rel=1e-3)


def test_kl_weight_ramp_and_total_with_a_scheduled_kl():
    w = losses.WEIGHTS
    assert losses.kl_weight(0.3, ramp=False) == w.kl
    assert losses.kl_weight(0.0, ramp=True) == w.kl
    assert losses.kl_weight(losses.KL_RAMP_END, ramp=True) == pytest.approx(w.kl_final)
    assert losses.kl_weight(1.0, ramp=True) == pytest.approx(w.kl_final)
    terms = {"kl": torch.tensor(2.0), "foot": torch.tensor(1.0)}
    assert float(losses.total(terms, kl=0.5)) == pytest.approx(1.0 + w.foot)
    with pytest.raises(ValueError, match="unknown loss terms"):
        losses.total({"kl_final": torch.tensor(1.0)})


def test_weight_overrides_name_one_weight_and_total_uses_the_set_weights():
    base = losses.LossWeights()
    w = losses.with_overrides(base, ["seam=4", "foot=0"])
    assert (w.seam, w.foot, w.vertex) == (4.0, 0.0, base.vertex)
    for bad, msg in (("sea=4", "NAME one of"), ("seam", "NAME one of"), ("seam=x", "needs a number"),
                     ("seam=-1", ">= 0"), ("seam=nan", ">= 0")):
        with pytest.raises(ValueError, match=msg):
            losses.with_overrides(base, [bad])
    terms = {"seam": torch.tensor(1.0), "vertex": torch.tensor(1.0)}
    saved = losses.WEIGHTS
    try:
        assert float(losses.total(terms)) == pytest.approx(saved.seam + saved.vertex)
        losses.set_weights(w)
        assert float(losses.total(terms)) == pytest.approx(4.0 + base.vertex)  # the module's weights now
        assert float(losses.total(terms, weights=base)) == pytest.approx(base.seam + base.vertex)
    finally:
        losses.set_weights(saved)
