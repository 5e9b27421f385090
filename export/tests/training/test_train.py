"""Training: a short run lowers the loss, resume continues, checkpoints, the output bias start."""

import json

import numpy as np
import pytest
import torch

from export.geometry.skeleton import PARENTS
from export.models import ActorConfig, MACVAEConfig, build_model, load_checkpoint
from export.training import train
from export.training.examples import synthetic
from export.training.losses import BodyVertices


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def tiny_body():
    rng = np.random.default_rng(0)
    rest = rng.normal(size=(52, 3)) * 0.2
    rest[0] = 0
    pos = rng.normal(size=(200, 3)) * 0.4
    idx = rng.integers(0, 22, size=(200, 4))
    w = rng.random((200, 4))
    return BodyVertices(rest, PARENTS, pos, idx, w / w.sum(1, keepdims=True), count=32)


def _run(tmp_path, kind, steps, resume=False):
    labels = ["a", "b", "c"]
    tr = synthetic(kind, 32, 3, seed=1)
    va = synthetic(kind, 8, 3, seed=2)
    common = dict(labels=labels, d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64, dropout=0.0)
    cfg = MACVAEConfig(**common) if kind == "macvae" else ActorConfig(**common)
    return train.train(cfg, tr, va, tiny_body(), str(tmp_path / kind), minutes=5, batch_size=8, lr=2e-3,
                       resume=resume, max_steps=steps, log_every_s=0.0, val_every_s=1e9)


def test_macvae_short_run_lowers_val_loss_and_resumes(tmp_path):
    res = _run(tmp_path, "macvae", 12)
    curve = [json.loads(x) for x in (tmp_path / "macvae" / "curve.jsonl").read_text().splitlines()]
    assert curve[0]["step"] == 0 and curve[-1]["step"] == 12
    assert curve[-1]["val_total"] < 0.8 * curve[0]["val_total"]
    model, cfg = load_checkpoint(str(tmp_path / "macvae" / "ckpt.pt"))
    assert cfg.d_model == 32
    res2 = _run(tmp_path, "macvae", 15, resume=True)
    assert res2["step"] == 15 and res2["elapsed_s"] >= res["elapsed_s"]
    log = (tmp_path / "macvae" / "log.txt").read_text()
    assert '"event": "resume", "step": 12' in log and "steps_per_cpu_s" in log


def test_actor_short_run_lowers_val_loss(tmp_path):
    _run(tmp_path, "actor", 12)
    curve = [json.loads(x) for x in (tmp_path / "actor" / "curve.jsonl").read_text().splitlines()]
    assert curve[-1]["val_total"] < 0.8 * curve[0]["val_total"]


@pytest.mark.parametrize("kind", ["macvae", "actor"])
def test_output_bias_starts_at_the_mean_target_frame(kind):
    d = synthetic(kind, 12, 3, seed=5)
    mean = train.mean_target_frame(d)
    # by hand: the frames each example must produce
    rows = [d.frames[i, int(d.prev_len[i]):int(d.prev_len[i] + d.trans_len[i] + d.curr_len[i])] for i in range(len(d))]
    torch.testing.assert_close(mean, torch.cat(rows).mean(0))
    common = dict(labels=["a", "b", "c"], d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64, dropout=0.0)
    model = build_model(MACVAEConfig(**common) if kind == "macvae" else ActorConfig(**common))
    train.init_output_bias(model, mean)
    layer = model.dec_out.conv if kind == "macvae" else model.out
    torch.testing.assert_close(layer.bias.detach(), mean)
    # The 6D rows of every joint start on the data's side: the identity-like rest, never near zero.
    a1 = mean[:312].reshape(52, 6)[:, :3]
    assert float(a1.norm(dim=-1).min()) > 0.5


def test_seam_offset_model_starts_by_holding_the_last_prev_frame():
    """init_hold_start: an untrained seam_offset MACVAE continues S_p without a jump (the mean-residual
    bias made the first frame jump by the data's mean travel); the default init does not."""
    d = synthetic("macvae", 6, 3, seed=4)
    common = dict(labels=["a", "b", "c"], d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64, dropout=0.0,
                  seam_offset=True)
    torch.manual_seed(0)
    model = build_model(MACVAEConfig(**common))
    n, w = len(d), d.frames.shape[1]
    t = torch.arange(w)[None, :]
    prev = d.frames * (t < d.prev_len[:, None])[..., None]
    z = torch.zeros(n, model.config.latent)

    def first_gap():
        out = model.generate(prev, d.prev_len, d.trans_len, d.curr_len, d.action, d.style, z, z)
        return float((out[:, :1] - model.anchor_frame(prev, d.prev_len)[:, None]).abs().max())

    before = first_gap()  # PyTorch's default init: a random residual
    train.init_hold_start(model)
    after = first_gap()
    assert before > 0.5 and after < 0.05 * before, (before, after)


ISSUE15 = dict(seam_offset=True, prior_loss=True, foot_contact=True, accel_matched=True, kl_ramp=True)


def test_macvae_with_the_issue15_flags_trains_on_every_named_term(tmp_path):
    """Each flag turns its term on (validation reports them); the run lowers the prior-path loss."""
    tr = synthetic("macvae", 32, 3, seed=1)
    va = synthetic("macvae", 8, 3, seed=2)
    cfg = MACVAEConfig(labels=["a", "b", "c"], d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64,
                       dropout=0.0, canon="face_front_xy", **ISSUE15)
    res = train.train(cfg, tr, va, tiny_body(), str(tmp_path / "m"), minutes=5, batch_size=8, lr=2e-3,
                      max_steps=15, log_every_s=0.0, val_every_s=1e9)
    assert {"vertex", "pose", "accel_ms2", "foot", "prior_vertex", "seam", "kl"} <= set(res["val"])
    assert "accel" not in res["val"]
    # the hold start (init_hold_start) is already close on this slow synthetic motion and Adam's first
    # steps leave it; what must hold is that the prior path is then learned
    curve = [json.loads(x) for x in (tmp_path / "m" / "curve.jsonl").read_text().splitlines()]
    logged = [json.loads(x) for x in (tmp_path / "m" / "log.txt").read_text().splitlines()]
    worst = max(r["prior_vertex"] for r in logged if "prior_vertex" in r)
    assert curve[-1]["val_prior_vertex"] < 0.5 * worst
    _, config = load_checkpoint(str(tmp_path / "m" / "ckpt.pt"))
    assert all(getattr(config, k) is True for k in ISSUE15) and config.canon == "face_front_xy"


def test_pairs_are_recorded_real_and_synthetic_apart(tmp_path):
    tr = synthetic("macvae", 16, 3, seed=1)
    tr.synthetic = torch.arange(16) % 2 == 0
    va = synthetic("macvae", 4, 3, seed=2)
    cfg = MACVAEConfig(labels=["a", "b", "c"], d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64, dropout=0.0)
    train.train(cfg, tr, va, tiny_body(), str(tmp_path / "p"), minutes=5, batch_size=8, max_steps=1,
                log_every_s=0.0, val_every_s=1e9)
    data = torch.load(tmp_path / "p" / "ckpt.pt", weights_only=False)["data"]
    assert sum(data["pairs"].values()) == 8 and sum(data["pairs_synthetic"].values()) == 8


def test_actor_foot_contact_term():
    from export.models import Actor
    tr = synthetic("actor", 8, 3, seed=1)
    m = Actor(ActorConfig(labels=["a", "b", "c"], d_model=32, n_heads=4, enc_layers=1, dec_layers=1, ff=64,
                          dropout=0.0, foot_contact=True))
    terms = train.step_losses(m, tr, tiny_body())
    assert "foot" in terms and torch.isfinite(terms["foot"])


def test_weight_option_is_kept_in_the_checkpoint_and_resume_goes_on_with_it(tmp_path):
    from export.training import losses
    saved = losses.WEIGHTS
    common = ["--kind", "macvae", "--name", "w", "--runs", str(tmp_path), "--synthetic", "16", "--d-model", "32",
              "--layers", "1", "--ff", "64", "--batch-size", "4", "--val-windows", "4", "--minutes", "5"]
    try:
        train.main(common + ["--max-steps", "2", "--weight", "seam=4"])
        state = torch.load(tmp_path / "w" / "ckpt.pt", weights_only=False)
        assert state["weights"]["seam"] == 4.0
        losses.set_weights(saved)
        train.main(common + ["--max-steps", "3", "--resume"])  # no --weight: the run's own
        state = torch.load(tmp_path / "w" / "ckpt.pt", weights_only=False)
        assert state["step"] == 3 and state["weights"]["seam"] == 4.0
        with pytest.raises(SystemExit, match="seam must be a finite number"):
            train.main(common + ["--max-steps", "4", "--resume", "--weight", "seam=-2"])
    finally:
        losses.set_weights(saved)


def test_init_starts_a_new_run_from_another_runs_weights(tmp_path):
    """--init: the new run starts from the other run's weights, with its own config field
    (posterior_noise), step count and log; a checkpoint of other shapes is refused by name."""
    common = ["--kind", "macvae", "--runs", str(tmp_path), "--synthetic", "16", "--d-model", "32", "--layers", "1",
              "--ff", "64", "--batch-size", "4", "--val-windows", "4", "--minutes", "5"]
    train.main(common + ["--name", "a", "--max-steps", "6"])
    src = str(tmp_path / "a" / "ckpt.pt")
    train.main(common + ["--name", "b", "--max-steps", "0", "--init", src, "--posterior-noise", "0"])
    train.main(common + ["--name", "fresh", "--max-steps", "0"])
    a, b, fresh = (torch.load(tmp_path / n / "ckpt.pt", weights_only=False) for n in ("a", "b", "fresh"))
    assert all(torch.equal(a["model"][k], b["model"][k]) for k in a["model"])
    assert not all(torch.equal(a["model"][k], fresh["model"][k]) for k in a["model"])  # 6 steps moved the weights
    assert b["step"] == 0 and a["step"] == 6
    assert b["config"]["posterior_noise"] == 0.0 and a["config"]["posterior_noise"] == 1.0
    assert '"init": "' + src + '"' in (tmp_path / "b" / "log.txt").read_text()
    with pytest.raises(SystemExit, match="does not fit this run's architecture flags"):
        train.main(common[:4] + ["--synthetic", "16", "--d-model", "64", "--layers", "1", "--ff", "64",
                                 "--batch-size", "4", "--val-windows", "4", "--minutes", "5",
                                 "--name", "c", "--max-steps", "1", "--init", src])
    with pytest.raises(SystemExit, match="--init starts a new run"):
        train.main(common + ["--name", "a", "--max-steps", "7", "--init", src, "--resume"])
