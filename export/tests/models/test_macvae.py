"""MACVAE: shapes, masking, what each prior sees, ablation flags, checkpoints, errors."""

import pytest
import torch

from export.models import MACVAE, MACVAEConfig, build_model, load_checkpoint, save_checkpoint
from export.models import layers as L
from export.tests.models.tiny import D, tiny_model


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def tiny(**kw) -> MACVAE:
    return tiny_model(MACVAEConfig, ("walk", "kick", "wave"), **kw)


def inputs(b=3, seed=1):
    g = torch.Generator().manual_seed(seed)
    prev = torch.randn(b, 120, 315, generator=g)
    lp = torch.tensor([30, 50, 10])[:b]
    lt = torch.tensor([5, 3, 10])[:b]
    lc = torch.tensor([40, 60, 100])[:b]
    act = torch.tensor([0, 1, 2])[:b]
    st = torch.tensor([0, 1, 1])[:b]
    return prev, lp, lt, lc, act, st, torch.randn(b, D, generator=g), torch.randn(b, D, generator=g)


def test_generate_shape_and_zero_tail():
    m = tiny()
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    out = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    assert out.shape == (3, 120, 315)
    for i in range(3):
        n = int(lt[i] + lc[i])
        assert torch.all(out[i, n:] == 0)
        assert torch.all(out[i, :n].abs().sum(-1) > 0)


def test_frames_after_prev_len_are_ignored():
    m = tiny()
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    a = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    prev2 = prev.clone()
    for i in range(3):
        prev2[i, int(lp[i]):] = 100.0
    b = m.generate(prev2, lp, lt, lc, act, st, zp, zc)
    assert torch.allclose(a, b)
    # a shorter prev tensor is padded, same result
    c = m.generate(prev[:, :60], lp, lt, lc, act, st, zp, zc)
    assert torch.allclose(a, c)


@pytest.mark.parametrize("frames,sees_old", [(4, False), ("all", True)])
def test_prevnet_window(frames, sees_old):
    """PrevNet 4 sees only the last 4 frames of S_p; 'all' sees older frames too."""
    m = tiny(prevnet_frames=frames)
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    mu, _ = m.prior(prev, lp, act, st)
    prev2 = prev.clone()
    prev2[:, 0] += 1.0  # frame 0 is older than the last 4 frames of every S_p here (lp >= 10)
    mu2, _ = m.prior(prev2, lp, act, st)
    assert torch.allclose(mu[:, 1], mu2[:, 1])  # CurrNet never sees S_p
    assert (not torch.allclose(mu[:, 0], mu2[:, 0])) == sees_old
    prev3 = prev.clone()
    prev3[torch.arange(3), lp - 1] += 1.0  # last frame: always seen
    mu3, _ = m.prior(prev3, lp, act, st)
    assert not torch.allclose(mu[:, 0], mu3[:, 0])


def test_latents_drive_their_segments():
    m = tiny()
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    a = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    b = m.generate(prev, lp, lt, lc, act, st, zp, zc + 1.0)
    assert not torch.allclose(a, b)
    c = m.generate(prev, lp, lt, lc, act, st, zp + 1.0, zc)
    assert not torch.allclose(a, c)


def test_shared_latent_ignores_z_p():
    m = tiny(shared_latent=True)
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    a = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    b = m.generate(prev, lp, lt, lc, act, st, zp + 3.0, zc)
    assert torch.allclose(a, b)
    out = m(prev, lp, lt, lc, act, act, st)
    assert out["post_mu"].shape == (3, 1, D) and out["prior_mu"].shape == (3, 1, D)


def test_style_changes_prior_only_with_use_style():
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    for use_style in (False, True):
        m = tiny(use_style=use_style)
        torch.nn.init.normal_(m.curr_lv.weight)
        if use_style:
            torch.nn.init.normal_(m.style_lv.weight)
        a = m.generate(prev, lp, lt, lc, act, st, zp, zc)
        b = m.generate(prev, lp, lt, lc, act, 1 - st, zp, zc)
        assert torch.allclose(a, b) != use_style


def test_training_pass_and_gradients():
    m = tiny()
    m.train()
    prev, lp, lt, lc, act, st, _, _ = inputs()
    out = m(prev, lp, lt, lc, act.flip(0), act, st)
    assert out["motion"].shape == (3, 120, 315)
    assert out["post_mu"].shape == (3, 2, D)
    out["motion"].abs().mean().backward()
    assert m.enc_in.weight.grad is not None and m.enc_in.weight.grad.abs().sum() > 0
    assert m.post.conv.weight.grad.abs().sum() > 0


def test_postprocessor_starts_as_identity():
    m = tiny()
    x = torch.randn(2, 120, 315)
    assert torch.allclose(m.post(x), x, atol=1e-6)


def test_layered_encoding_restarts_at_split():
    split = torch.tensor([7, 0])
    pe = L.layered_encoding(20, split, 16)
    f = torch.arange(20).expand(2, 20)
    assert torch.allclose(pe[..., :8], L.sinusoidal(f, 8))
    assert torch.allclose(pe[0, 7:, 8:], L.sinusoidal(torch.arange(13)[None], 8)[0])
    assert torch.allclose(pe[0, :7, 8:], L.sinusoidal(torch.arange(7)[None], 8)[0])
    assert torch.allclose(pe[1, :, 8:], L.sinusoidal(f[:1], 8)[0])


def test_checkpoint_roundtrip(tmp_path):
    m = tiny(prevnet_frames="all", canon="zero")
    path = str(tmp_path / "m.pt")
    save_checkpoint(path, m, {"step": 3})
    m2, cfg = load_checkpoint(path)
    assert cfg == m.config and cfg.prevnet_frames == "all" and cfg.canon == "zero"
    args = inputs()
    assert torch.equal(m.generate(*args), m2.generate(*args))
    assert isinstance(build_model(cfg), MACVAE)


@pytest.mark.parametrize("bad,msg", [
    (dict(lc=torch.tensor([40, 60, 120])), "<= 120"),
    (dict(act=torch.tensor([0, 1, 3])), "action"),
    (dict(lp=torch.tensor([0, 50, 10])), "prev_len"),
    (dict(lt=torch.tensor([5.0, 3.0, 10.0])), "trans_len"),
])
def test_bad_input_errors(bad, msg):
    m = tiny()
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    vals = dict(lp=lp, lt=lt, lc=lc, act=act)
    vals.update(bad)
    with pytest.raises(ValueError, match=msg):
        m.generate(prev, vals["lp"], vals["lt"], vals["lc"], vals["act"], st, zp, zc)


def test_bad_config_errors():
    with pytest.raises(ValueError, match="MACVAEConfig.*canon"):
        MACVAEConfig(labels=("a",), canon="yaw")
    with pytest.raises(ValueError, match="MACVAEConfig.*prevnet_frames"):
        MACVAEConfig(labels=("a",), prevnet_frames=0)


def test_seam_offset_zero_residual_reproduces_the_last_prev_frame():
    """seam_offset: with the decoder's output layer at zero, every generated frame is the last S_p frame."""
    m = tiny(seam_offset=True)
    with torch.no_grad():
        m.dec_out.conv.weight.zero_()
        m.dec_out.conv.bias.zero_()
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    out = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    for i in range(3):
        n = int(lt[i] + lc[i])
        anchor = MACVAE.anchor_frame(prev[i:i + 1], lp[i:i + 1])[0]  # the last S_p frame, 6D orthonormalized
        assert torch.allclose(out[i, :n], anchor.expand(n, -1), atol=1e-5)
        assert torch.allclose(anchor[312:], prev[i, int(lp[i]) - 1, 312:])
    plain = tiny(seam_offset=False)
    plain.load_state_dict(m.state_dict())
    out2 = plain.generate(prev, lp, lt, lc, act, st, zp, zc)
    assert out2[0, 0].abs().max() < 1e-5  # without the flag the same weights give zeros, not the anchor


def test_post_residual_holds_the_anchor_and_cannot_mix_channels():
    """post_residual: a zero residual still gives the last S_p frame (through the postprocessor, which
    also sees the S_p frames as residuals), and the postprocessor filters each channel on its own, so
    no decoder output can be carried into another channel (the private basis of the 315x315 conv)."""
    m = tiny(seam_offset=True, post_residual=True)
    assert m.post.conv.weight.shape[1] == 1  # (315, 1, k): depthwise
    with torch.no_grad():
        m.dec_out.conv.weight.zero_()
        m.dec_out.conv.bias.zero_()
        m.post.conv.weight.add_(torch.randn(m.post.conv.weight.shape, generator=torch.Generator().manual_seed(1)) * 0.1)
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    with torch.no_grad():
        m.post.conv.weight[:, 0, :] /= m.post.conv.weight[:, 0, :].sum(-1, keepdim=True)  # taps sum to 1
    out = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    for i in range(3):
        n = int(lt[i] + lc[i])
        anchor = MACVAE.anchor_frame(prev[i:i + 1], lp[i:i + 1])[0]
        # beyond the kernel's reach into S_p every generated frame is the anchor exactly
        assert torch.allclose(out[i, 2:n], anchor.expand(n - 2, -1), atol=1e-5)
    with torch.no_grad():
        m.dec_out.conv.bias[5] = 0.3  # a residual on channel 5 only
    out2 = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    changed = (out2 - out).abs().amax(dim=(0, 1)) > 1e-6
    assert changed[5] and int(changed.sum()) == 1
    with pytest.raises(ValueError, match="post_residual needs seam_offset"):
        MACVAEConfig(labels=("a",), post_residual=True)


def test_issue15_flags_round_trip_and_old_configs_load_with_old_behaviour():
    c = MACVAEConfig(labels=("a", "b"), seam_offset=True, prior_loss=True, foot_contact=True,
                     accel_matched=True, kl_ramp=True, canon="face_front_xy")
    assert MACVAEConfig.from_dict(c.to_dict()) == c
    old = {k: v for k, v in c.to_dict().items()
           if k not in ("seam_offset", "prior_loss", "foot_contact", "accel_matched", "kl_ramp")}
    old["canon"] = "face_front"
    o = MACVAEConfig.from_dict(old)
    assert (o.seam_offset, o.prior_loss, o.foot_contact, o.accel_matched, o.kl_ramp) == (False,) * 5
    with pytest.raises(ValueError, match="canon must be one of"):
        MACVAEConfig(labels=("a",), canon="upright")


def test_seam_offset_anchor_is_orthonormalized_so_fed_back_6d_cannot_drift():
    """A generated frame's raw 6D fed back as S_p (scaled, sheared) gives the same anchor as the clean one."""
    from export.geometry import frame as frame_mod
    from export.geometry import rotations as R
    g = torch.Generator().manual_seed(3)
    rots = R.axis_angle_to_matrix(torch.randn(1, 52, 3, generator=g))
    clean = frame_mod.pack(rots, torch.randn(1, 3, generator=g))  # (1, 315)
    d6 = clean[:, :312].reshape(1, 52, 2, 3)
    drifted = torch.cat((torch.stack((3.0 * d6[:, :, 0], 0.5 * d6[:, :, 1] + 0.2 * d6[:, :, 0]), 2).reshape(1, 312),
                         clean[:, 312:]), 1)
    lp = torch.tensor([1])
    a = MACVAE.anchor_frame(clean[:, None], lp)
    b = MACVAE.anchor_frame(drifted[:, None], lp)
    assert torch.allclose(a, clean, atol=1e-5) and torch.allclose(b, clean, atol=1e-5)


def test_label_memory_makes_the_prior_decode_depend_on_the_label_with_fixed_z():
    """With label_memory the action reaches the decoder outside z: same prev, same z, same CurrNet
    output (tokens zeroed) -> a different label still changes the motion; without the flag it cannot."""
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    for flag in (False, True):
        m = tiny(label_memory=flag, seam_offset=True, post_residual=True).eval()
        with torch.no_grad():
            m.curr_mu.weight.zero_()
            m.curr_lv.weight.fill_(-30.0)  # sigma ~ 0: z_c is the same for every label
            a = m.generate(prev, lp, lt, lc, act, st, zp, zc)
            b = m.generate(prev, lp, lt, lc, (act + 1) % 3, st, zp, zc)
        diff = float((a - b).abs().max())
        assert (diff > 1e-4) if flag else (diff < 1e-6), (flag, diff)


def test_prev_memory_sees_the_last_frames_and_masks_frames_before_zero():
    """prev_memory: a change in frame prev_len-1-j (j < k) changes the output; a change before the k
    frames does not; with prev_len < k the missing tokens are masked (no NaN, finite output)."""
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    m = tiny(prev_memory=6, prevnet_frames=1).eval()
    base = m.generate(prev, lp, lt, lc, act, st, zp, zc)
    inside, outside = prev.clone(), prev.clone()
    inside[0, int(lp[0]) - 4] += 1.0   # inside the 6 memory frames, outside PrevNet's 1
    outside[0, int(lp[0]) - 9] += 1.0  # before them
    assert float((m.generate(inside, lp, lt, lc, act, st, zp, zc) - base)[0].abs().max()) > 1e-4
    assert float((m.generate(outside, lp, lt, lc, act, st, zp, zc) - base)[0].abs().max()) < 1e-6
    short = m.generate(prev, torch.tensor([2, 3, 1]), lt, lc, act, st, zp, zc)
    assert torch.isfinite(short).all()


@pytest.mark.parametrize("init", [0.0, -4.0])
def test_logvar_init_starts_every_latent_at_that_sigma(init):
    """logvar_init (issue #15): posterior, PrevNet and CurrNet log-variances start near `init`, so with -4
    a sample z = mu + sigma * eps is mu to within sigma 0.14 instead of sigma 1 (z was noise to the
    decoder, which then learned to hold the anchor). Default 0 = the checkpoints before it."""
    m = tiny(logvar_init=init, use_style=True)
    prev, lp, lt, lc, act, st, zp, zc = inputs()
    window = prev.clone()
    _, post_lv = m.posterior(window, lp, lt, lc, act, act, st)
    _, prior_lv = m.prior(prev * 0, lp, act, st)  # zero S_p: PrevNet adds only its bias
    assert torch.allclose(prior_lv, torch.full_like(prior_lv, init) + m.prev_lv.bias.detach()[None, None] *
                          torch.tensor([1.0, 0.0])[None, :, None], atol=1e-6)
    sigma = post_lv.mul(0.5).exp().mean().item()
    assert abs(sigma - torch.tensor(init / 2).exp().item()) < 0.5 * torch.tensor(init / 2).exp().item()


def test_logvar_init_is_saved_and_old_configs_load_with_zero(tmp_path):
    m = tiny(logvar_init=-4.0)
    assert MACVAEConfig.from_dict(m.config.to_dict()).logvar_init == -4.0
    old = m.config.to_dict()
    del old["logvar_init"]
    assert MACVAEConfig.from_dict(old).logvar_init == 0.0


def test_posterior_noise_zero_decodes_the_posterior_mean():
    """posterior_noise 0 (issue #15): the training pass decodes mu whatever eps is; at 1 eps moves the output."""
    prev, lp, lt, lc, act, st, _, _ = inputs()
    for noise, same in ((0.0, True), (1.0, False)):
        m = tiny(posterior_noise=noise)
        m.train()
        g = torch.Generator().manual_seed(4)
        a = m(prev, lp, lt, lc, act.flip(0), act, st, eps=torch.randn(3, 2, D, generator=g))["motion"]
        b = m(prev, lp, lt, lc, act.flip(0), act, st, eps=torch.randn(3, 2, D, generator=g))["motion"]
        mu = m(prev, lp, lt, lc, act.flip(0), act, st, eps=torch.zeros(3, 2, D))["motion"]
        assert torch.allclose(a, b) == same
        assert torch.allclose(a, mu) == same
    with pytest.raises(ValueError, match="posterior_noise must be >= 0"):
        tiny(posterior_noise=-0.5)
