"""Training at scale: one GPU, many GPUs or many CPU processes, with PyTorch's own engine (torchrun +
DistributedDataParallel). The same model, examples and losses as export/training/train.py; this module
is the device / process layer around them (docs/training.md).

    python -m export train --kind macvae --name babel --corpus export/.cache/babel_corpus --preset official \
        --minutes 60 --device auto                         # one process: CUDA when present, else CPU
    torchrun --nproc_per_node 8 -m export.train --kind macvae --name babel ... # DDP, one process a GPU
    torchrun --nproc_per_node 2 -m export train --kind macvae --name babel ... # the same (gloo on CPU)

- Device: --device auto takes cuda:<LOCAL_RANK> when CUDA is present, else the CPU. On CUDA the forward
  pass and the losses run under bf16 autocast (--no-bf16 turns it off); weights and optimizer stay fp32.
- Processes: under torchrun (WORLD_SIZE > 1) the process group is nccl on CUDA, gloo on CPU; the
  model (with the loss, so the prior-path decode is inside DDP's forward too) is wrapped in
  DistributedDataParallel. --batch-size is PER PROCESS: the global batch is batch_size x world size.
  Every rank computes its own loss (means over its own valid frames, as the single-process loss);
  DDP averages the gradients, so the step equals a single process on the global batch when the
  ranks' shards have equal valid frame counts (and exactly so in export/tests/training/test_distributed.py).
- Data order: a DistributedSampler over the examples, one seeded permutation per epoch (seed + epoch),
  each rank taking every world-th example of it. The examples consumed so far are always a prefix of
  that permutation (`windows_in_epoch`), so a resume continues the same epoch after the same prefix,
  whatever the new world size: resume works across a change in the number of processes.
- Budget: --minutes is wall-clock training time of the run (all resumes; validation excluded), measured
  on rank 0 and broadcast with the stop decision each step, so all ranks stop at the same step;
  --max-steps stops at a step count. Checkpoints, log.txt and curve.jsonl come from rank 0 only; the
  log reports windows per second (global, all ranks).
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import time
from dataclasses import dataclass
from typing import Callable

import torch
import torch.distributed as dist
import torch.nn as nn
from torch.utils.data.distributed import DistributedSampler

from ..models import build_model, config_from_dict, read_checkpoint, save_checkpoint
from . import losses
from .examples import Data

Tensor = torch.Tensor


@dataclass(frozen=True)
class Steps:
    """The single-process loop's pieces this layer runs (export/training/train.py passes its own, so
    the two loops share one step and this module does not import train.py)."""
    step_losses: Callable
    init_output: Callable  # (model, train_data, mean_init) -> what the log records


@dataclass(frozen=True)
class Runtime:
    rank: int
    world: int
    local_rank: int
    device: torch.device
    backend: str | None  # None: a single process, no process group

    @property
    def main(self) -> bool:
        return self.rank == 0


def env_rank() -> int:
    """This process's rank as torchrun set it (0 outside torchrun), before any process group exists."""
    return int(os.environ.get("RANK", "0"))


def launched_by_torchrun() -> bool:
    return "LOCAL_RANK" in os.environ and "WORLD_SIZE" in os.environ


def setup(device: str = "auto") -> Runtime:
    """The device and (under torchrun) the process group: nccl on CUDA, gloo on CPU."""
    if device not in ("auto", "cpu", "cuda"):
        raise ValueError(f"distributed.setup: device must be auto, cpu or cuda, got {device!r}")
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local = int(os.environ.get("LOCAL_RANK", "0"))
    cuda = torch.cuda.is_available() and device != "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("distributed.setup: --device cuda but torch.cuda.is_available() is False")
    dev = torch.device(f"cuda:{local}") if cuda else torch.device("cpu")
    if cuda:
        torch.cuda.set_device(dev)
    backend = None
    if world > 1:
        backend = "nccl" if cuda else "gloo"
        if not dist.is_initialized():
            dist.init_process_group(backend=backend, init_method="env://", world_size=world, rank=rank)
    return Runtime(rank, world, local, dev, backend)


def teardown(rt: Runtime) -> None:
    if rt.backend is not None and dist.is_initialized():
        dist.destroy_process_group()


class PrefixSampler(DistributedSampler):
    """DistributedSampler whose epoch may start after `offset` examples of its permutation.

    The epoch's permutation is torch.randperm(N) seeded with seed + epoch (as DistributedSampler's);
    the examples left after the offset are dealt round-robin, rank r taking positions r, r + W, ...;
    the last incomplete round is dropped. So after k batches of b on every rank, the consumed examples
    are exactly the first offset + k b W of the permutation."""

    def __init__(self, n: int, world: int, rank: int, seed: int, offset: int = 0):
        super().__init__(range(n), num_replicas=world, rank=rank, shuffle=True, seed=seed, drop_last=True)
        self.offset = offset

    def indices(self) -> list[int]:
        g = torch.Generator()
        g.manual_seed(self.seed + self.epoch)
        perm = torch.randperm(len(self.dataset), generator=g).tolist()[self.offset:]
        n = len(perm) // self.num_replicas * self.num_replicas
        return perm[self.rank:n:self.num_replicas]

    def __iter__(self):
        return iter(self.indices())

    def __len__(self) -> int:
        return (len(self.dataset) - self.offset) // self.num_replicas


class StepLoss(nn.Module):
    """The model and the loss body as one module, so DistributedDataParallel's forward covers the
    whole training step (the posterior decode and the prior-path decode of train.step_losses)."""

    def __init__(self, model: nn.Module, body: losses.BodyVertices, step_losses: Callable):
        super().__init__()
        self.model = model
        self.body = body
        self.step_losses = step_losses

    def forward(self, frames, prev_len, trans_len, curr_len, prev_action, action, style,
                zero_noise: bool = False) -> dict[str, Tensor]:
        batch = Data(frames, prev_len, trans_len, curr_len, prev_action, action, style)
        return self.step_losses(self.model, batch, self.body, eps_zero=zero_noise)


def to_device(data: Data, device: torch.device) -> Data:
    nb = device.type == "cuda"
    return Data(*(None if getattr(data, k) is None else getattr(data, k).to(device, non_blocking=nb)
                  for k in data.__dataclass_fields__))


def _batch_args(b: Data) -> tuple:
    return (b.frames, b.prev_len, b.trans_len, b.curr_len, b.prev_action, b.action, b.style)


def _log(run_dir: str, record: dict, name: str = "log.txt") -> None:
    line = json.dumps(record)
    with open(os.path.join(run_dir, name), "a") as f:
        f.write(line + "\n")
    print(line, flush=True)


@torch.no_grad()
def validate(model, val: Data, body, batch_size: int, autocast, step_losses: Callable) -> dict[str, float]:
    model.eval()
    sums: dict[str, float] = {}
    for i in range(0, len(val), batch_size):
        b = val.take(torch.arange(i, min(i + batch_size, len(val)), device=val.frames.device))
        with autocast():
            terms = step_losses(model, b, body, eps_zero=True)
        terms = {k: v.float() for k, v in terms.items()}
        terms["total"] = losses.total(terms)
        for k, v in terms.items():
            sums[k] = sums.get(k, 0.0) + float(v) * len(b)
    model.train()
    return {k: v / max(len(val), 1) for k, v in sums.items()}


def train_scaled(model_config, train_data: Data, val_data: Data, body: losses.BodyVertices, run_dir: str,
                 minutes: float, rt: Runtime, batch_size: int = 16, lr: float = 1e-4, seed: int = 0,
                 resume: bool = False, max_steps: int | None = None, bf16: bool = True,
                 log_every_s: float = 20.0, val_every_s: float = 60.0, ckpt_every_s: float = 60.0,
                 extra_info: dict | None = None, mean_init: bool = True, *, steps: Steps,
                 zero_noise: bool = False, validate_at_end: bool = True) -> dict:
    """The training loop on rt's device and process group (module docstring). zero_noise: posterior
    means and zero prior latents instead of random draws (the validation setting), for exact
    comparisons between runs; training proper keeps it off."""
    ckpt = os.path.join(run_dir, "ckpt.pt")
    if rt.main:
        os.makedirs(run_dir, exist_ok=True)
    torch.manual_seed(seed)  # the same initial weights on every rank (DDP also broadcasts rank 0's)
    step, elapsed, epoch, in_epoch = 0, 0.0, 0, 0
    if resume:
        state = read_checkpoint(ckpt)
        model_config = config_from_dict(state["config"])
        model = build_model(model_config)
        model.load_state_dict(state["model"])
        step, elapsed = int(state["step"]), float(state["elapsed_s"])
        epoch, in_epoch = int(state.get("epoch", 0)), int(state.get("windows_in_epoch", 0))
        opt_state = state["optimizer"]
    else:
        model = build_model(model_config)
        steps.init_output(model, train_data, mean_init)
        opt_state = None
        if rt.main:
            for name in ("log.txt", "curve.jsonl"):
                if os.path.exists(os.path.join(run_dir, name)):
                    os.remove(os.path.join(run_dir, name))
    model.to(rt.device).train()
    body = body.to(rt.device)
    opt = torch.optim.AdamW(model.parameters(), lr=lr)
    if opt_state is not None:
        opt.load_state_dict(opt_state)
    cuda = rt.device.type == "cuda"
    use_bf16 = bf16 and cuda

    def autocast():
        return torch.autocast(device_type=rt.device.type, dtype=torch.bfloat16, enabled=use_bf16)

    step_module = StepLoss(model, body, steps.step_losses)
    if rt.world > 1:
        ddp = nn.parallel.DistributedDataParallel
        # the body's buffers are constants: no buffer sync at each forward (the newer keyword where it exists)
        sync = ({"forward_sync_buffers": False} if "forward_sync_buffers" in inspect.signature(ddp.__init__).parameters
                else {"broadcast_buffers": False})
        step_module = ddp(step_module, device_ids=[rt.device.index] if cuda else None, **sync)
    val_dev = to_device(val_data, rt.device)
    n, global_batch = len(train_data), batch_size * rt.world
    if n < global_batch:
        raise ValueError(f"distributed.train_scaled: {n} training examples, fewer than one global batch "
                         f"({batch_size} x {rt.world} processes)")
    labels = list(model.config.labels)
    pair_counts: dict[str, int] = {}
    pair_synthetic: dict[str, int] = {}
    if model.config.kind == "macvae":
        syn = train_data.synthetic.tolist() if train_data.synthetic is not None else [False] * n
        for a, b, is_syn in zip(train_data.prev_action.tolist(), train_data.action.tolist(), syn):
            key = f"{labels[a]}|{labels[b]}"
            counts = pair_synthetic if is_syn else pair_counts
            counts[key] = counts.get(key, 0) + 1
    data_info = {"train_examples": n, "val_examples": len(val_data), "pairs": pair_counts,
                 "pairs_synthetic": pair_synthetic, **(extra_info or {})}
    if rt.main:
        _log(run_dir, {"event": "resume" if resume else "start", "step": step, "elapsed_s": round(elapsed, 1),
                       "config": model.config.to_dict(), "params": sum(p.numel() for p in model.parameters()),
                       "train": n, "val": len(val_data), "batch_size_per_process": batch_size,
                       "world_size": rt.world, "global_batch": global_batch, "device": str(rt.device),
                       "backend": rt.backend, "bf16_autocast": use_bf16, "lr": lr, "seed": seed,
                       "minutes": minutes, "max_steps": max_steps, "epoch": epoch, "windows_in_epoch": in_epoch,
                       "weights": losses.WEIGHTS.to_dict(), **(extra_info or {})})

    def save():
        g = torch.Generator().manual_seed(seed + step)
        save_checkpoint(ckpt, model, {"optimizer": opt.state_dict(), "step": step, "elapsed_s": elapsed,
                                      "epoch": epoch, "windows_in_epoch": in_epoch, "world_size": rt.world,
                                      "rng": torch.get_rng_state(), "gen": g.get_state(), "lr": lr,
                                      "batch_size": batch_size, "seed": seed, "data": data_info,
                                      "clock": "wall"})

    torch.manual_seed(seed * 1_000_003 + rt.rank * 7919 + step)  # noise: per rank, reproducible on resume
    budget = minutes * 60.0
    sampler = PrefixSampler(n, rt.world, rt.rank, seed, in_epoch)
    sampler.set_epoch(epoch)
    order, pos = sampler.indices(), 0
    base, t0 = elapsed, time.time()
    last_log = last_val = last_ckpt = elapsed
    log_steps, log_t, acc = 0, time.time(), {}
    flag = torch.zeros(2, device=rt.device)
    if rt.main and not resume and val_every_s > 0:
        v = validate(model, val_dev, body, 64, autocast, steps.step_losses)
        _log(run_dir, {"elapsed_s": 0.0, "step": 0, **{f"val_{k}": round(x, 6) for k, x in v.items()}}, "curve.jsonl")
    while True:
        if rt.main:  # rank 0's clock decides, for every rank
            flag[0] = float(elapsed >= budget or (max_steps is not None and step >= max_steps))
            flag[1] = elapsed
        if rt.world > 1:
            dist.broadcast(flag, src=0)
        if flag[0].item() > 0:
            break
        progress = float(flag[1].item()) / max(budget, 1e-9)
        if pos + batch_size > len(order):  # this rank's shard is used up: the next epoch, from its start
            epoch, in_epoch = epoch + 1, 0
            sampler = PrefixSampler(n, rt.world, rt.rank, seed, 0)
            sampler.set_epoch(epoch)
            order, pos = sampler.indices(), 0
        idx = torch.tensor(order[pos:pos + batch_size])
        pos += batch_size
        batch = to_device(train_data.take(idx), rt.device)
        with autocast():
            terms = step_module(*_batch_args(batch), zero_noise=zero_noise)
        terms = {k: v.float() for k, v in terms.items()}
        loss = losses.total(terms, kl=losses.kl_weight(progress, getattr(model.config, "kl_ramp", False)))
        if not torch.isfinite(loss):
            raise FloatingPointError(f"distributed: loss is {loss.item()} at step {step} on rank {rt.rank}: "
                                     f"{({k: float(v) for k, v in terms.items()})}")
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        step += 1
        in_epoch += global_batch
        log_steps += 1
        if rt.main:
            for k, v in terms.items():
                acc[k] = acc.get(k, 0.0) + v.item()
            acc["total"] = acc.get("total", 0.0) + loss.item()
            elapsed = base + time.time() - t0
            if elapsed - last_log >= log_every_s:
                if cuda:
                    torch.cuda.synchronize()
                dt = max(time.time() - log_t, 1e-9)
                _log(run_dir, {"step": step, "epoch": epoch, "elapsed_s": round(elapsed, 1),
                               "windows_per_s": round(log_steps * global_batch / dt, 2),
                               "steps_per_s": round(log_steps / dt, 3),
                               **{k: round(v / log_steps, 6) for k, v in acc.items()}})
                last_log, log_steps, log_t, acc = elapsed, 0, time.time(), {}
            if val_every_s > 0 and elapsed - last_val >= val_every_s:
                t_val = time.time()
                v = validate(model, val_dev, body, 64, autocast, steps.step_losses)
                base -= time.time() - t_val  # validation time does not count against the budget
                _log(run_dir, {"elapsed_s": round(elapsed, 1), "step": step,
                               **{f"val_{k}": round(x, 6) for k, x in v.items()}}, "curve.jsonl")
                last_val = elapsed
            if elapsed - last_ckpt >= ckpt_every_s:
                save()
                last_ckpt = elapsed
    v = {}
    if rt.main:
        if validate_at_end:
            v = validate(model, val_dev, body, 64, autocast, steps.step_losses)
            _log(run_dir, {"elapsed_s": round(elapsed, 1), "step": step,
                           **{f"val_{k}": round(x, 6) for k, x in v.items()}}, "curve.jsonl")
        save()
        wall = time.time() - t0
        _log(run_dir, {"event": "done", "step": step, "epoch": epoch, "elapsed_s": round(elapsed, 1),
                       "wall_s_this_session": round(wall, 1), "world_size": rt.world,
                       **{f"val_{k}": round(x, 6) for k, x in v.items()}})
    if rt.world > 1:
        dist.barrier()
    return {"step": step, "elapsed_s": elapsed, "val": v, "model": model}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    """The options of the device / process layer (python -m export train)."""
    g = ap.add_argument_group("device and processes (export/training/distributed.py, docs/training.md)")
    g.add_argument("--device", choices=["auto", "cpu", "cuda"], default="auto",
                   help="auto: CUDA when present, else CPU. CUDA, torchrun or --scaled use this module's loop "
                        "(wall-clock --minutes); one CPU process without them keeps the CPU-time loop")
    g.add_argument("--scaled", action="store_true", help="use this loop on one CPU process too")
    g.add_argument("--bf16", action=argparse.BooleanOptionalAction, default=True, help="bf16 autocast on CUDA")
    g.add_argument("--max-steps", type=int, help="stop after this many optimizer steps")
    g.add_argument("--log-every", type=float, default=20.0, help="seconds between log lines")
    g.add_argument("--ckpt-every", type=float, default=60.0, help="seconds between checkpoints")
    g.add_argument("--smplh", help="the user's SMPL-H model npz: the vertex-loss body (BABEL corpora); "
                                   "without it a BABEL corpus trains on joint positions")


def wanted(args) -> bool:
    """Whether `python -m export train` should use this loop."""
    return bool(args.scaled or launched_by_torchrun() or args.device == "cuda"
                or (args.device == "auto" and torch.cuda.is_available()))
