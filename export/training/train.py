"""Train MACVAE or ACTOR on the corpus (CPU), with a wall-clock budget and resumable checkpoints.

    nice python -m export train --kind macvae --name macvae --minutes 11
    nice python -m export train --kind macvae --name macvae_zero_canon --canon zero --minutes 11
    nice python -m export train --kind actor --name actor --minutes 11
    python -m export train ... --resume          # continue runs/<name>/ckpt.pt up to --minutes total
--minutes is CPU time of the (single-threaded) process, so runs sharing a busy machine get equal compute.

Data: train split only (mirrored copies included); validation = up to --val-windows examples of the val
split (mirrored copies included: 58 windows only), reconstructed with the posterior mean (eps = 0).
MACVAE windows are canonicalized whole with anchor = last frame of S_p (face-front or zero, as the
config's canon); ACTOR segments with anchor = their first frame (face-front), height kept.
Writes runs/<name>/: ckpt.pt (config inside), log.txt (progress), curve.jsonl (val loss vs time).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import torch

from ..models import ActorConfig, MACVAEConfig, build_model, config_from_dict, read_checkpoint, save_checkpoint
from . import bodies, distributed, losses
from .examples import Data, corpus_data, synthetic

Tensor = torch.Tensor

PRESETS = {  # name -> (d_model, n_heads, enc_layers, dec_layers, ff)
    "small": (128, 4, 2, 2, 512),
    "medium": (256, 4, 4, 4, 1024),
    "official": (512, 4, 8, 8, 2048),
}


def step_losses(model, batch: Data, body: losses.BodyVertices, eps_zero: bool = False) -> dict[str, Tensor]:
    """Forward + the named loss terms for one batch (which terms: the model config's flags)."""
    cfg = model.config
    dev = batch.frames.device
    if cfg.kind == "macvae":
        mu_shape = (batch.frames.shape[0], 1 if cfg.shared_latent else 2, cfg.latent)
        eps = torch.zeros(mu_shape, device=dev) if eps_zero else None
        out = model(batch.frames, batch.prev_len, batch.trans_len, batch.curr_len, batch.prev_action,
                    batch.action, batch.style, eps=eps)
        b, w, fd = batch.frames.shape
        n = batch.trans_len + batch.curr_len
        f = torch.arange(w, device=dev)[None, :]
        src = (f + batch.prev_len[:, None]).clamp(max=w - 1)  # output frame f <- window frame l_p + f
        target = torch.gather(batch.frames, 1, src[..., None].expand(-1, -1, fd))  # (B, W, 315)
        valid = f < n[:, None]
        ctx_idx = (batch.prev_len[:, None] - 2 + torch.arange(2, device=dev)[None, :]).clamp(min=0)  # last 2 S_p frames
        context = torch.gather(batch.frames, 1, ctx_idx[..., None].expand(-1, -1, fd))  # (B, 2, 315)
        target = target * valid[..., None].to(target.dtype)
    else:
        eps = torch.zeros(batch.frames.shape[0], cfg.latent, device=dev) if eps_zero else None
        out = model(batch.frames, batch.curr_len, batch.action, batch.style, eps=eps)
        target, context = batch.frames, None
        valid = torch.arange(batch.frames.shape[1], device=dev)[None, :] < batch.curr_len[:, None]
    terms = losses.motion_losses(out["motion"], target, valid, body, context=context,
                                 accel_matched=getattr(cfg, "accel_matched", False),
                                 foot_contact=cfg.foot_contact)
    terms["kl"] = losses.kl_divergence(out["post_mu"], out["post_logvar"], out["prior_mu"], out["prior_logvar"])
    if cfg.kind == "macvae" and cfg.prior_loss:
        keep = (f < batch.prev_len[:, None])[..., None].to(batch.frames.dtype)  # (B, W, 1): S_p only
        prev = batch.frames * keep
        shape = (b, cfg.latent)
        z_p, z_c = ((torch.zeros(shape, device=dev), torch.zeros(shape, device=dev)) if eps_zero
                    else (torch.randn(shape, device=dev), torch.randn(shape, device=dev)))
        prior_motion = model.sample(prev, batch.prev_len, batch.trans_len, batch.curr_len, batch.action,
                                    batch.style, z_p, z_c)  # (B, W, 315) output time
        terms.update(losses.prior_terms(prior_motion, target, context[:, -1], valid, body))
    return terms


@torch.no_grad()
def validate(model, val: Data, body, batch_size: int) -> dict[str, float]:
    model.eval()
    sums: dict[str, float] = {}
    for i in range(0, len(val), batch_size):
        b = val.take(torch.arange(i, min(i + batch_size, len(val))))
        terms = step_losses(model, b, body, eps_zero=True)
        terms["total"] = losses.total(terms)
        for k, v in terms.items():
            sums[k] = sums.get(k, 0.0) + float(v) * len(b)
    model.train()
    return {k: v / max(len(val), 1) for k, v in sums.items()}


def _log(run_dir: str, record: dict, name: str = "log.txt") -> None:
    line = json.dumps(record)
    with open(os.path.join(run_dir, name), "a") as f:
        f.write(line + "\n")
    print(line, flush=True)


def mean_target_frame(data: Data) -> Tensor:
    """The mean of the frames a model must produce (MACVAE: [T, S_c] of each window; ACTOR: the
    segment), (315,)."""
    w = data.frames.shape[1]
    t = torch.arange(w)[None, :]  # (1, W)
    start = data.prev_len[:, None]
    valid = (t >= start) & (t < start + data.trans_len[:, None] + data.curr_len[:, None])  # (N, W)
    return data.frames[valid].mean(0)


HOLD_START_GAIN = 0.01  # seam_offset: the output layer's weights are scaled by this at the start


def init_hold_start(model) -> None:
    """seam_offset: starts the residual layer at ~0 (zero bias, weights x HOLD_START_GAIN), so an
    untrained model holds the last S_p frame instead of jumping. The mean-residual bias (below) put
    the first generated frame 33 cm from the anchor (the mean travel of the continuation windows);
    after 1,531 steps the first frame still sat 6.4 cm off and the next ones froze (issue #15)."""
    conv = model.dec_out.conv
    with torch.no_grad():
        conv.bias.zero_()
        conv.weight.mul_(HOLD_START_GAIN)


def init_output_bias(model, mean_frame: Tensor) -> None:
    """Starts the output layer's bias at the mean target frame. From a near-zero start, the 6D rows
    of a joint can settle on the wrong side of zero: MACVAE runs that began so twisted spine1 and spine2
    ~177 deg in opposite senses (export/evaluation/joint_angles.py), a minimum the losses do not leave."""
    layer = model.dec_out.conv if model.config.kind == "macvae" else model.out
    with torch.no_grad():
        layer.bias.copy_(mean_frame.to(layer.bias.dtype))


def init_output(model, train_data: Data, mean_init: bool = True) -> str:
    """The output layer's start (seam_offset: hold the anchor; else the mean target frame); returns
    what the log records."""
    if getattr(model.config, "seam_offset", False):
        init_hold_start(model)
        return "hold start (zero residual)"
    if mean_init:
        init_output_bias(model, mean_target_frame(train_data))
        return "mean target frame"
    return "default"


def sampling_weights(data: Data, change_weight: float) -> Tensor | None:
    """Per-window draw weights (N,) of MACVAE windows: change_weight for windows whose label changes, 1 for
    the rest; None for uniform epochs (change_weight 1). ACTOR data has no label change (its prev_action
    is a 0 placeholder), so main() passes 1 for ACTOR."""
    if change_weight == 1.0:
        return None
    if change_weight <= 0:
        raise ValueError(f"train: change_weight must be > 0, got {change_weight}")
    change = (data.prev_action != data.action).to(torch.float64)
    return 1.0 + (change_weight - 1.0) * change


def epoch_order(n: int, weights: Tensor | None, gen: torch.Generator) -> Tensor:
    """One epoch's order of n windows: a permutation (weights None), or n draws with replacement by weight."""
    if weights is None:
        return torch.randperm(n, generator=gen)
    return torch.multinomial(weights, n, replacement=True, generator=gen)


def train(model_config, train_data: Data, val_data: Data, body: losses.BodyVertices, run_dir: str,
          minutes: float, batch_size: int = 32, lr: float = 1e-4, seed: int = 0, resume: bool = False,
          log_every_s: float = 20.0, val_every_s: float = 60.0, ckpt_every_s: float = 60.0,
          max_steps: int | None = None, extra_info: dict | None = None, mean_init: bool = True,
          warmup_steps: int = 0, change_weight: float = 1.0, init: str | None = None) -> dict:
    """The training loop. The budget is CPU time of this process (time.process_time, one thread),
    summed over all resumes: on a shared machine wall-clock would hand runs unequal compute.
    Validation time is not counted. Logs give both CPU seconds (elapsed_s) and wall seconds.
    init: a checkpoint whose model weights start a new run (its own config, optimizer, step and budget)."""
    os.makedirs(run_dir, exist_ok=True)
    ckpt = os.path.join(run_dir, "ckpt.pt")
    torch.manual_seed(seed)
    step, elapsed = 0, 0.0
    gen = torch.Generator().manual_seed(seed)
    if resume:
        state = read_checkpoint(ckpt)
        model_config = config_from_dict(state["config"])
        model = build_model(model_config)
        model.load_state_dict(state["model"])
        opt = torch.optim.AdamW(model.parameters(), lr=lr)
        opt.load_state_dict(state["optimizer"])
        step, elapsed = int(state["step"]), float(state["elapsed_s"])
        torch.set_rng_state(state["rng"])
        gen.set_state(state["gen"])
        _log(run_dir, {"event": "resume", "step": step, "elapsed_s": round(elapsed, 1)})
    else:
        for name in ("log.txt", "curve.jsonl"):
            if os.path.exists(os.path.join(run_dir, name)):
                os.remove(os.path.join(run_dir, name))
        model = build_model(model_config)
        output_init = init_output(model, train_data, mean_init) if init is None else f"weights of {init}"
        if init is not None:
            load_init(model, init)
        opt = torch.optim.AdamW(model.parameters(), lr=lr)
        n_params = sum(p.numel() for p in model.parameters())
        _log(run_dir, {"event": "start", "config": model_config.to_dict(), "params": n_params,
                       "train": len(train_data), "val": len(val_data), "batch_size": batch_size, "lr": lr,
                       "seed": seed, "minutes": minutes, "weights": losses.WEIGHTS.to_dict(),
                       "output_bias": output_init,
                       **(extra_info or {})})
    model.train()

    labels = list(model.config.labels)
    pair_counts: dict[str, int] = {}
    pair_synthetic: dict[str, int] = {}
    if model.config.kind == "macvae":  # what the bundle's pairs_seen must describe (real / synthetic)
        syn = train_data.synthetic.tolist() if train_data.synthetic is not None else [False] * len(train_data)
        for a, b, is_syn in zip(train_data.prev_action.tolist(), train_data.action.tolist(), syn):
            key = f"{labels[a]}|{labels[b]}"
            counts = pair_synthetic if is_syn else pair_counts
            counts[key] = counts.get(key, 0) + 1
    data_info = {"train_examples": len(train_data), "val_examples": len(val_data), "pairs": pair_counts,
                 "pairs_synthetic": pair_synthetic, **(extra_info or {})}

    def save():
        save_checkpoint(ckpt, model, {"optimizer": opt.state_dict(), "step": step, "elapsed_s": elapsed,
                                      "rng": torch.get_rng_state(), "gen": gen.get_state(),
                                      "weights": losses.WEIGHTS.to_dict(),
                                      "lr": lr, "batch_size": batch_size, "seed": seed, "data": data_info})

    budget = minutes * 60.0
    t0, base, wall0 = time.process_time(), elapsed, time.time()
    last_log = last_val = last_ckpt = elapsed
    log_steps, log_t, acc = 0, elapsed, {}
    draw = sampling_weights(train_data, change_weight)
    order, pos = epoch_order(len(train_data), draw, gen), 0
    if not resume:
        v = validate(model, val_data, body, 64)
        _log(run_dir, {"elapsed_s": 0.0, "step": 0, **{f"val_{k}": round(x, 6) for k, x in v.items()}}, "curve.jsonl")
    while elapsed < budget and (max_steps is None or step < max_steps):
        if pos + batch_size > len(order):
            order, pos = epoch_order(len(train_data), draw, gen), 0
        batch = train_data.take(order[pos:pos + batch_size])
        pos += batch_size
        terms = step_losses(model, batch, body)
        loss = losses.total(terms, kl=losses.kl_weight(elapsed / budget, getattr(model.config, "kl_ramp", False)))
        if not torch.isfinite(loss):
            raise FloatingPointError(f"train: loss is {loss.item()} at step {step}: {({k: float(v) for k, v in terms.items()})}")
        if warmup_steps:
            for g in opt.param_groups:
                g["lr"] = lr * min(1.0, (step + 1) / warmup_steps)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        step += 1
        log_steps += 1
        for k, v in terms.items():
            acc[k] = acc.get(k, 0.0) + v.item()
        acc["total"] = acc.get("total", 0.0) + loss.item()
        elapsed = base + time.process_time() - t0
        if elapsed - last_log >= log_every_s:
            _log(run_dir, {"step": step, "elapsed_s": round(elapsed, 1), "wall_s": round(time.time() - wall0, 1),
                           "steps_per_cpu_s": round(log_steps / max(elapsed - log_t, 1e-9), 3),
                           "windows_per_cpu_s": round(log_steps * batch_size / max(elapsed - log_t, 1e-9), 2),
                           **{k: round(v / log_steps, 6) for k, v in acc.items()}})
            last_log, log_steps, log_t, acc = elapsed, 0, elapsed, {}
        if elapsed - last_val >= val_every_s:
            t_val = time.process_time()
            v = validate(model, val_data, body, 64)
            base -= time.process_time() - t_val  # validation time does not count against the budget
            _log(run_dir, {"elapsed_s": round(elapsed, 1), "wall_s": round(time.time() - wall0, 1), "step": step,
                           **{f"val_{k}": round(x, 6) for k, x in v.items()}}, "curve.jsonl")
            last_val = elapsed
        if elapsed - last_ckpt >= ckpt_every_s:
            save()
            last_ckpt = elapsed
    v = validate(model, val_data, body, 64)
    _log(run_dir, {"elapsed_s": round(elapsed, 1), "step": step, **{f"val_{k}": round(x, 6) for k, x in v.items()}},
         "curve.jsonl")
    save()
    _log(run_dir, {"event": "done", "step": step, "elapsed_s": round(elapsed, 1),
                   "wall_s_this_session": round(time.time() - wall0, 1),
                   **{f"val_{k}": round(x, 6) for k, x in v.items()}})
    return {"step": step, "elapsed_s": elapsed, "val": v}


def load_init(model, path: str) -> None:
    """Start `model` from another run's weights (train --init). The checkpoint must hold the same kind and
    the same shapes; training-only config fields (posterior_noise, loss flags) may differ."""
    state = read_checkpoint(path)
    if state["config"].get("kind") != model.config.kind:
        raise SystemExit(f"train: --init {path!r} holds a {state['config'].get('kind')} checkpoint, not {model.config.kind}")
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as e:
        first = str(e).strip().splitlines()[:3]
        raise SystemExit(f"train: --init {path!r} does not fit this run's architecture flags: {' '.join(first)}") from None


def make_config(args, labels: list[str], styles: list[str]):
    d, h, le, ld, ff = PRESETS[args.preset]
    d = args.d_model or d
    le = args.layers or le
    ld = args.layers or ld
    ff = args.ff or ff
    common = dict(labels=labels, styles=styles, use_style=args.use_style, d_model=d, n_heads=h,
                  enc_layers=le, dec_layers=ld, ff=ff, dropout=args.dropout)
    if args.kind == "actor":
        return ActorConfig(**common, foot_contact=args.foot_contact)
    pf = args.prevnet_frames
    return MACVAEConfig(**common, canon=args.canon, shared_latent=args.shared_latent,
                        prevnet_frames=pf if pf == "all" else int(pf), seam_offset=args.seam_offset,
                        post_residual=args.post_residual and args.seam_offset, prior_loss=args.prior_loss, foot_contact=args.foot_contact,
                        accel_matched=args.accel_matched, kl_ramp=args.kl_ramp,
                        prev_memory=args.prev_memory, prev_memory_gain=args.prev_memory_gain,
                        label_memory=args.label_memory, logvar_init=args.logvar_init,
                        posterior_noise=args.posterior_noise)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m export train", description=__doc__.split("\n")[0])
    ap.add_argument("--kind", choices=["macvae", "actor"], required=True)
    ap.add_argument("--name", required=True, help="run folder runs/<name>")
    ap.add_argument("--runs", default="runs")
    ap.add_argument("--minutes", type=float, required=True,
                    help="training budget in CPU minutes of this process (all resumes; validation excluded)")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--no-mean-init", action="store_true",
                    help="leave the output bias at PyTorch's default (runs before 2026-12-13 17:00 UTC)")
    ap.add_argument("--preset", choices=sorted(PRESETS), default="small")
    ap.add_argument("--d-model", type=int)
    ap.add_argument("--layers", type=int, help="encoder and decoder layers")
    ap.add_argument("--ff", type=int)
    ap.add_argument("--dropout", type=float, default=0.0,
                    help="official 0.1; 0 by default here: short CPU budgets, and CPU dropout costs ~15%% of a step")
    ap.add_argument("--use-style", action="store_true")
    ap.add_argument("--canon", choices=["face_front", "face_front_xy", "zero"], default="face_front_xy",
                    help="face_front_xy (default, issue #15): face-front keeping the absolute height")
    flag = argparse.BooleanOptionalAction
    ap.add_argument("--seam-offset", action=flag, default=True, help="MACVAE: decode residuals on the last S_p frame")
    ap.add_argument("--post-residual", action=flag, default=True,
                    help="MACVAE: the postprocessor smooths residuals per channel (needs --seam-offset)")
    ap.add_argument("--prior-loss", action=flag, default=True, help="MACVAE: reconstruction + seam terms on a prior decode")
    ap.add_argument("--foot-contact", action=flag, default=True, help="foot velocity ~ 0 where the real foot is planted")
    ap.add_argument("--accel-matched", action=flag, default=True, help="MACVAE: acceleration L1 vs the real one, m/s^2")
    ap.add_argument("--kl-ramp", action=flag, default=True, help="MACVAE: KL weight ramps to WEIGHTS.kl_final")
    ap.add_argument("--prev-memory", type=int, default=0,
                    help="MACVAE: the decoder's cross-attention also sees the last k S_p frames (0 = off)")
    ap.add_argument("--prev-memory-gain", type=float, default=25.0,
                    help="MACVAE: scale of the S_p residual tokens (gain 1 left them varying 0.016 across windows "
                         "against a token norm of 1.8: the decoder could not tell windows apart, issue #15)")
    ap.add_argument("--label-memory", action=flag, default=False,
                    help="MACVAE: the decoder's cross-attention also sees a token of the action label")
    ap.add_argument("--logvar-init", type=float, default=0.0,
                    help="MACVAE: start of every latent log-variance (0 = sigma 1, the runs before issue #15 "
                         "candidate 4; -4 = sigma 0.14, so z carries the window from the first step)")
    ap.add_argument("--posterior-noise", type=float, default=1.0,
                    help="MACVAE: scale of the posterior sample's noise in training (0 = decode the posterior mean; "
                         "issue #15, measured once in docs/training.md: no gain)")
    ap.add_argument("--init", metavar="CKPT",
                    help="start a new run from this checkpoint's weights (same architecture flags; a fresh "
                         "optimizer, step count and budget). Not with --resume")
    ap.add_argument("--warmup-steps", type=int, default=0,
                    help="learning rate ramps linearly from 0 over the first N steps (0 = off)")
    ap.add_argument("--change-weight", type=float, default=1.0,
                    help="MACVAE: windows whose label changes (real or synthesized) are drawn this many times "
                         "as often as same-label ones (1 = uniform epochs)")
    ap.add_argument("--extra-windows", default="continuation,synthetic",
                    help="MACVAE: training windows beside the real boundaries (comma list of continuation, "
                         "synthetic; '' for none)")
    ap.add_argument("--max-junction-gap-cm", type=float, default=None,
                    help="MACVAE: leave out junction windows whose clip gap exceeds this (default: "
                         "export.data.extra_windows.MAX_JUNCTION_GAP_CM)")
    ap.add_argument("--weight", action="append", default=[], metavar="NAME=VALUE",
                    help="replace one loss weight of export/training/losses.py WEIGHTS for this run (repeatable; "
                         "kept in the checkpoint, so --resume goes on with the run's weights unless named again)")
    ap.add_argument("--prevnet-frames", default="4", help="4 or 'all'")
    ap.add_argument("--shared-latent", action="store_true")
    ap.add_argument("--batch-size", type=int, default=16)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--vertices", type=int, default=128, help="body vertices in the vertex losses")
    ap.add_argument("--val-windows", type=int, default=256)
    ap.add_argument("--val-every", type=float, default=60.0, help="seconds")
    ap.add_argument("--corpus", default="export/.cache/corpus")
    ap.add_argument("--body", default="public/models/body.bin")
    ap.add_argument("--synthetic", type=int, default=0, help="train on N synthetic examples instead")
    distributed.add_arguments(ap)
    args = ap.parse_args(argv)
    if args.init and args.resume:
        raise SystemExit("train: --init starts a new run; --resume continues one (give one of them)")
    torch.set_num_threads(args.threads)
    base = losses.WEIGHTS
    if args.resume:  # the run's own weights (checkpoints before --weight have none: the defaults)
        saved_w = read_checkpoint(os.path.join(args.runs, args.name, "ckpt.pt")).get("weights")
        base = losses.LossWeights(**saved_w) if saved_w else base
    try:
        losses.set_weights(losses.with_overrides(base, args.weight))
    except ValueError as e:
        raise SystemExit(f"train: --weight: {e}") from None
    corpus_source = "synthetic"
    if args.synthetic:
        labels, styles = [f"synthetic{i}" for i in range(4)], ["none"]
        tr = synthetic(args.kind, args.synthetic, len(labels), seed=1)
        va = synthetic(args.kind, min(args.val_windows, 64), len(labels), seed=2)
        source = f"synthetic ({args.synthetic})"
    else:
        from ..data.corpus_data import load_corpus
        corpus = load_corpus(args.corpus)
        labels, styles = list(corpus.labels), list(corpus.styles)
        canon = "face_front" if args.kind == "actor" else args.canon
        if args.resume:  # the run's own canonicalization, whatever this command line says
            saved = read_checkpoint(os.path.join(args.runs, args.name, "ckpt.pt"))["config"]
            if saved.get("kind") != args.kind:
                raise SystemExit(f"train: run {args.name!r} holds a {saved.get('kind')} checkpoint, not {args.kind}")
            canon = saved.get("canon", canon)
        extra = tuple(k for k in args.extra_windows.split(",") if k) if args.kind == "macvae" else ()
        if corpus.info.get("source") == "babel" and extra:  # BABEL: its own windows only (no extras built)
            if distributed.env_rank() == 0:
                print(f"train: a BABEL corpus has no {', '.join(extra)} windows; training on its windows only", flush=True)
            extra, args.extra_windows = (), ""
        from ..data.extra_windows import MAX_JUNCTION_GAP_CM
        gap = args.max_junction_gap_cm if args.max_junction_gap_cm is not None else MAX_JUNCTION_GAP_CM
        tr = corpus_data(corpus, args.kind, "train", canon, mirrored=None, extra=extra, max_junction_gap_cm=gap)
        # validation: the real boundaries and (if used) the continuations of the val split
        va = corpus_data(corpus, args.kind, "val", canon, mirrored=None,
                         extra=tuple(k for k in extra if k == "continuation"), max_junction_gap_cm=gap)
        if len(va) > args.val_windows:
            va = va.take(torch.randperm(len(va), generator=torch.Generator().manual_seed(0))[:args.val_windows])
        source = args.corpus
        corpus_source = corpus.info.get("source", "bandai-namco")
    body, body_info = bodies.training_body(corpus_source, args.body, args.vertices, args.smplh)
    run_dir = os.path.join(args.runs, args.name)
    cfg = make_config(args, labels, styles)
    info = {"data": source, "vertices": args.vertices, "threads": args.threads,
            "extra_windows": args.extra_windows if args.kind == "macvae" else "", **body_info}
    if body_info.get("loss_body") == "joints" and distributed.env_rank() == 0:
        print(f"train: {body_info['note']}", flush=True)
    change_weight = args.change_weight if args.kind == "macvae" else 1.0
    if distributed.wanted(args) and (args.warmup_steps or change_weight != 1.0 or args.init):
        raise SystemExit("train: --warmup-steps, --change-weight and --init are not implemented in the CUDA / DDP loop "
                         f"yet (got {args.warmup_steps}, {change_weight}, {args.init}); leave them at 0, 1 and unset there")
    if distributed.wanted(args):  # CUDA, torchrun or --scaled: the device / DDP layer (docs/training.md)
        rt = distributed.setup(args.device)
        try:
            distributed.train_scaled(cfg, tr, va, body, run_dir, args.minutes, rt, args.batch_size, args.lr,
                                     args.seed, args.resume, args.max_steps, args.bf16, args.log_every,
                                     args.val_every, args.ckpt_every, info, not args.no_mean_init,
                                     steps=distributed.Steps(step_losses, init_output))
        finally:
            distributed.teardown(rt)
        return
    info.update(warmup_steps=args.warmup_steps, change_weight=change_weight)
    if args.init:
        info.update(init=args.init)
    train(cfg, tr, va, body, run_dir, args.minutes, args.batch_size, args.lr, args.seed, args.resume,
          val_every_s=args.val_every, extra_info=info, mean_init=not args.no_mean_init, max_steps=args.max_steps,
          warmup_steps=args.warmup_steps, change_weight=change_weight, init=args.init)
