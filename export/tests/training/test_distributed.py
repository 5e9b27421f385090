"""The device / DDP layer (export/training/distributed.py) on CPU with gloo: two processes after one
step hold identical weights, equal to one process on the same global batch; resume across a change in
world size; the sampler's prefix rule."""

from __future__ import annotations

import os
import socket

import pytest
import torch
import torch.multiprocessing as mp

from export.models import MACVAEConfig, read_checkpoint
from export.training import distributed, losses
from export.training.bodies import joint_positions
from export.training.examples import Data, synthetic
from export.training.train import init_output, step_losses
from export.body.asset import load_body

pytestmark = pytest.mark.usefixtures("one_thread")
STEPS = distributed.Steps(step_losses, init_output)
LABELS = ("a", "b", "c", "d")


def config() -> MACVAEConfig:
    # foot_contact off: its mean runs over planted frames, whose count differs between the shards
    return MACVAEConfig(labels=LABELS, d_model=16, n_heads=2, enc_layers=1, dec_layers=1, ff=32, dropout=0.0,
                        canon="face_front_xy", seam_offset=True, prior_loss=True, accel_matched=True,
                        kl_ramp=False, foot_contact=False)  # kl_ramp: its weight follows the wall clock


def data(n: int = 8) -> Data:
    """Windows of one set of lengths: every rank's frame-weighted loss means have equal denominators,
    so the mean of the ranks' gradients is the gradient of the global batch."""
    d = synthetic("macvae", n, len(LABELS), seed=3)
    full = lambda v: torch.full((n,), v, dtype=torch.long)  # noqa: E731
    return Data(d.frames.double(), full(20), full(5), full(40), d.prev_action, d.action, d.style)


def body():
    b = load_body("public/models/body.bin")
    return joint_positions(b.rest_joints, b.parents).double()


def float64():
    """The comparisons run in float64: AdamW's first step is ~ lr * g / (|g| + eps), which turns the
    float32 rounding of a gradient summed in another order into up to 1.3e-6 of weight (measured)."""
    torch.set_default_dtype(torch.float64)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank(rank: int, world: int, port: int, run_dir: str, batch: int, resume: bool, steps: int, out: str):
    os.environ.update({"MASTER_ADDR": "127.0.0.1", "MASTER_PORT": str(port), "RANK": str(rank),
                       "WORLD_SIZE": str(world), "LOCAL_RANK": str(rank)})
    torch.set_num_threads(1)
    float64()
    rt = distributed.setup("cpu")
    try:
        res = distributed.train_scaled(config(), data(), data(4), body(), run_dir, 10.0, rt, batch_size=batch,
                                       resume=resume, max_steps=steps, val_every_s=0, log_every_s=1e9,
                                       steps=STEPS, zero_noise=True, validate_at_end=False)
        torch.save({k: v.detach().clone() for k, v in res["model"].state_dict().items()}, f"{out}.rank{rank}.pt")
    finally:
        distributed.teardown(rt)


def run_world(world: int, run_dir: str, batch: int, out: str, resume: bool = False, steps: int = 1) -> None:
    """train_scaled on `world` spawned CPU processes (gloo), as torchrun would start them."""
    mp.start_processes(_rank, args=(world, free_port(), run_dir, batch, resume, steps, out), nprocs=world,
                       join=True, start_method="spawn")


def single(run_dir: str, batch: int, steps: int = 1, resume: bool = False) -> dict:
    rt = distributed.Runtime(0, 1, 0, torch.device("cpu"), None)
    float64()
    try:
        res = distributed.train_scaled(config(), data(), data(4), body(), run_dir, 10.0, rt, batch_size=batch,
                                       resume=resume, max_steps=steps, val_every_s=0, log_every_s=1e9,
                                       steps=STEPS, zero_noise=True, validate_at_end=False)
    finally:
        torch.set_default_dtype(torch.float32)
    return res["model"].state_dict()


def max_diff(a: dict, b: dict) -> float:
    assert a.keys() == b.keys()
    return max(float((a[k].double() - b[k].double()).abs().max()) for k in a)


@pytest.fixture(scope="module")
def ddp_run(tmp_path_factory):
    """One step of 2 gloo ranks x 2 windows (its run folder and each rank's weights)."""
    tmp = tmp_path_factory.mktemp("ddp")
    run_world(2, str(tmp / "ddp"), 2, str(tmp / "w"))
    return tmp


def test_two_gloo_ranks_equal_one_process_on_the_global_batch(ddp_run, tmp_path):
    r0, r1 = torch.load(ddp_run / "w.rank0.pt"), torch.load(ddp_run / "w.rank1.pt")
    ref = single(str(tmp_path / "one"), 4)                        # 1 process x 4 windows
    init = single(str(tmp_path / "zero"), 4, steps=0)
    assert max_diff(r0, r1) == 0.0                                # both ranks hold the same weights
    assert max_diff(r0, ref) <= 1e-6                              # = the single-process step
    assert max_diff(ref, init) > 1e-5                             # (and the step did move the weights)
    state = read_checkpoint(str(ddp_run / "ddp" / "ckpt.pt"))     # rank 0 wrote the checkpoint
    assert state["step"] == 1 and state["world_size"] == 2 and state["windows_in_epoch"] == 4


def test_resume_across_a_change_of_world_size(ddp_run, tmp_path):
    """The 2-rank run (1 step, batch 2 a rank) resumed on 1 process (batch 4) for 2 more steps = three
    single-process steps of 4 windows: the resumed run continues the same permutation after the same
    prefix (and into the next epoch: 8 windows)."""
    import shutil
    run = str(tmp_path / "run")
    shutil.copytree(ddp_run / "ddp", run)
    resumed = single(run, 4, steps=3, resume=True)
    ref = single(str(tmp_path / "ref"), 4, steps=3)
    state = read_checkpoint(os.path.join(run, "ckpt.pt"))
    assert state["step"] == 3 and state["epoch"] == 1 and state["world_size"] == 1
    assert max_diff(resumed, ref) <= 1e-6


def test_prefix_sampler_consumes_a_prefix_of_one_permutation():
    n, seed = 23, 5
    full = distributed.PrefixSampler(n, 1, 0, seed).indices()
    for world in (1, 2, 3):
        shards = [distributed.PrefixSampler(n, world, r, seed, offset=7).indices() for r in range(world)]
        k = min(len(s) for s in shards) // 2 * 2  # two batches of ... on every rank
        seen = sorted(i for s in shards for i in s[:k])
        assert seen == sorted(full[7:7 + k * world])
    s = distributed.PrefixSampler(n, 2, 0, seed)
    s.set_epoch(1)
    assert s.indices() != distributed.PrefixSampler(n, 2, 0, seed).indices()  # a new permutation per epoch


def test_setup_rejects_cuda_without_a_gpu():
    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    with pytest.raises(RuntimeError, match="--device cuda"):
        distributed.setup("cuda")
