"""ACTOR: shapes, masking, conditioning, checkpoints, errors."""

import pytest
import torch

from export.models import Actor, ActorConfig, load_checkpoint, save_checkpoint
from export.tests.models.tiny import D, tiny_model


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def tiny(**kw) -> Actor:
    return tiny_model(ActorConfig, ("walk", "kick"), **kw)


def args(b=3):
    g = torch.Generator().manual_seed(2)
    return (torch.tensor([0, 1, 0])[:b], torch.tensor([0, 1, 1])[:b], torch.tensor([10, 120, 57])[:b],
            torch.randn(b, D, generator=g))


def test_generate_shape_and_zero_tail():
    m = tiny()
    a, s, n, z = args()
    out = m.generate(a, s, n, z)
    assert out.shape == (3, 120, 315)
    for i in range(3):
        assert torch.all(out[i, int(n[i]):] == 0)
        assert torch.all(out[i, :int(n[i])].abs().sum(-1) > 0)


def test_label_noise_and_style_condition_the_output():
    a, s, n, z = args()
    for use_style in (False, True):
        m = tiny(use_style=use_style)
        base = m.generate(a, s, n, z)
        assert not torch.allclose(base, m.generate(1 - a, s, n, z))
        assert not torch.allclose(base, m.generate(a, s, n, z + 1.0))
        assert torch.allclose(base, m.generate(a, 1 - s, n, z)) != use_style


def test_encoder_ignores_padding():
    m = tiny()
    a, s, n, _ = args()
    x = torch.randn(3, 120, 315)
    mu, lv = m.posterior(x, n, a, s)
    x2 = x.clone()
    x2[0, 10:] = 50.0
    x2[2, 57:] = -50.0
    mu2, lv2 = m.posterior(x2, n, a, s)
    assert torch.allclose(mu, mu2, atol=1e-5) and torch.allclose(lv, lv2, atol=1e-5)
    x2[0, 9] += 1.0
    assert not torch.allclose(mu, m.posterior(x2, n, a, s)[0])


def test_training_pass_and_gradients():
    m = tiny()
    m.train()
    a, s, n, _ = args()
    out = m(torch.randn(3, 120, 315), n, a, s)
    assert out["post_mu"].shape == (3, 1, D) and out["prior_logvar"].shape == (3, 1, D)
    out["motion"].abs().mean().backward()
    assert m.frame_in.weight.grad.abs().sum() > 0


def test_checkpoint_roundtrip(tmp_path):
    m = tiny(use_style=True)
    path = str(tmp_path / "a.pt")
    save_checkpoint(path, m)
    m2, cfg = load_checkpoint(path)
    assert cfg == m.config
    assert torch.equal(m.generate(*args()), m2.generate(*args()))


def test_bad_inputs():
    m = tiny()
    a, s, n, z = args()
    with pytest.raises(ValueError, match="Actor.*length"):
        m.generate(a, s, torch.tensor([10, 121, 5]), z)
    with pytest.raises(ValueError, match="Actor.*length"):
        m.generate(a, s, torch.tensor([0, 12, 5]), z)
    with pytest.raises(ValueError, match="Actor.*action"):
        m.generate(torch.tensor([0, 2, 0]), s, n, z)
    with pytest.raises(ValueError, match="Actor.generate: z"):
        m.generate(a, s, n, z[:, :5])
    with pytest.raises(FileNotFoundError, match="load_checkpoint"):
        load_checkpoint("/nonexistent/ckpt.pt")
