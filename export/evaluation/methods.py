"""The methods the evaluation compares, each as one function from real previous motions to
[S_p, T, S_c] triples (issue #14), and the hook that post-processes a method's motion before metrics.

Every method gets the REAL S_p of a test boundary (the paper's protocol) and a requested label with
its transition / action lengths:
- `macvae` and its ablations (`macvae_zero_canon`, `macvae_prevnet_all`, `macvae_shared_latent`):
  rollout.macvae_step on S_p.
- `actor_interp`: ACTOR generates S_c; it is placed on S_p's last frame (baselines.align_to: yaw and
  horizontal position) and the transition is the slerp / lerp between S_p's last frame and S_c's first.
- `hold`: the transition repeats S_p's last frame; then the placed ACTOR S_c.
- `inertialized`: the placed ACTOR motion (one frame longer), inertialized from S_p
  (inertialize.py): the S_p -> S_c offset decays, critically damped, over the transition.
- `macvae_z0`: MACVAE with zero latent noise (its mean output), a diagnostic: does the seam pop without noise?
- `<method>+finish`: the method's motion passed through a post-process (below) before any metric.

Post-processing hook: `post` maps a method name to a callable
    finish(frames (N, 315), step_starts list[int], trans_lens list[int], rest_joints (52, 3),
           parents list[int], options dict) -> frames (N, 315)
(`find_finishing` wraps export/finishing's finish_motion in it). For a triple the whole [S_p, T, S_c] is passed
with step_starts [0, l_p] and trans_lens [0, l_t] (step 1 = S_p, step 2 = T then S_c); the returned
frames are cut back at the same lengths.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch

from . import baselines
from . import inertialize as inert
from .rollout import actor_step, macvae_step, style_ids

MACVAE_METHODS = ("macvae", "macvae_zero_canon", "macvae_prevnet_all", "macvae_shared_latent")
ACTOR_METHODS = ("actor_interp", "hold", "inertialized")
ZERO_NOISE = "macvae_z0"  # MACVAE with z_p = z_c = 0 (a diagnostic row of the boundary section)
FINISH = "+finish"

Triple = tuple[np.ndarray, np.ndarray, np.ndarray]
PostFn = Callable[..., np.ndarray]


@dataclass
class Generators:
    """What the methods need: the models (name -> model with .config and .generate), the body for
    post-processing, and the post hooks."""
    models: dict
    rest_joints: np.ndarray
    parents: list[int]
    post: dict[str, PostFn] = field(default_factory=dict)
    post_options: dict = field(default_factory=dict)

    def methods(self) -> list[str]:
        """Every method these models can run, in report order (post-processed ones after their base)."""
        out = [m for m in MACVAE_METHODS if m in self.models]
        if "actor" in self.models:
            out += list(ACTOR_METHODS)
        with_post = []
        for m in out:
            with_post.append(m)
            if m + FINISH in self.post:
                with_post.append(m + FINISH)
        return with_post


def _placed_actor(actor, prev: list[np.ndarray], action, length, style, gen) -> list[np.ndarray]:
    motions = actor_step(actor, action, length, style_ids(actor, style), gen)
    return [baselines.align_to(p[-1], m) for p, m in zip(prev, motions)]


def generate(name: str, gens: Generators, prev: list[np.ndarray], action: np.ndarray, trans_len: np.ndarray,
             curr_len: np.ndarray, style: np.ndarray, gen: torch.Generator, batch: int = 256) -> list[Triple]:
    """[S_p, T, S_c] for B previous motions and requested labels/lengths (module docstring)."""
    base = name[:-len(FINISH)] if name.endswith(FINISH) else name
    if name != base and name not in gens.post:
        raise ValueError(f"methods.generate: no post-process registered for {name!r}")
    out: list[Triple] = []
    for s in range(0, len(prev), batch):
        sl = slice(s, s + batch)
        out += _generate_base(base, gens, prev[sl], action[sl], trans_len[sl], curr_len[sl], style[sl], gen)
    if name != base:
        out = [finish_triple(gens.post[name], t, gens) for t in out]
    return out


class ZeroNoise:
    """A model behind the same `generate` interface with its latent noise (the last two inputs of MACVAE,
    the last of ACTOR) replaced by zeros: the mean output."""

    def __init__(self, model, n_noise: int):
        self.model, self.config, self.n_noise = model, model.config, n_noise

    def generate(self, *args):
        args = list(args)
        for k in range(1, self.n_noise + 1):
            args[-k] = torch.zeros_like(torch.as_tensor(args[-k]))
        return self.model.generate(*args)


def _generate_base(name, gens, prev, action, trans_len, curr_len, style, gen) -> list[Triple]:
    if name in MACVAE_METHODS or name == ZERO_NOISE:
        base = "macvae" if name == ZERO_NOISE else name
        if base not in gens.models:
            raise ValueError(f"methods.generate: no {base} model for {name!r}")
        m = gens.models[base] if name != ZERO_NOISE else ZeroNoise(gens.models[base], 2)
        t, c = macvae_step(m, prev, action, trans_len, curr_len, style_ids(m, style), gen)
        return list(zip(prev, t, c))
    if name not in ACTOR_METHODS:
        raise ValueError(f"methods.generate: unknown method {name!r} (known: {MACVAE_METHODS + ACTOR_METHODS})")
    actor = gens.models.get("actor")
    if actor is None:
        raise ValueError(f"methods.generate: {name} needs the actor model")
    if name == "inertialized":
        placed = _placed_actor(actor, prev, action, trans_len + curr_len + 1, style, gen)
        out = []
        for p, m, lt in zip(prev, placed, trans_len.tolist()):
            blended = inert.inertialize(p, m, int(lt))  # (lt + lc, 315)
            out.append((p, blended[:lt], blended[lt:]))
        return out
    placed = _placed_actor(actor, prev, action, curr_len, style, gen)
    if name == "hold":
        return [(p, inert.hold(p, int(lt)), c) for p, c, lt in zip(prev, placed, trans_len.tolist())]
    return [(p, baselines.interpolate(p[-1], c[0], int(lt)), c) for p, c, lt in zip(prev, placed, trans_len.tolist())]


def finish_triple(fn: PostFn, triple: Triple, gens: Generators) -> Triple:
    """Run a post-process over [S_p, T, S_c] and cut its output back at the same lengths."""
    p, t, c = triple
    frames = np.concatenate([p, t, c]).astype(np.float32)
    out = np.asarray(fn(frames, [0, len(p)], [0, len(t)], gens.rest_joints, gens.parents, dict(gens.post_options)))
    if out.shape != frames.shape:
        raise ValueError(f"methods.finish_triple: post-process returned shape {out.shape}, expected {frames.shape}")
    return out[:len(p)], out[len(p):len(p) + len(t)], out[len(p) + len(t):]


def find_finishing(sole_y: float | None = None, **stages) -> PostFn | None:
    """The post-process of export/finishing (issue #16) behind the hook's signature, or None when that
    package is absent. sole_y: the body's sole height (finishing.finish_body); stages: seams / ground /
    feet switches passed through (all on by default, as on the page)."""
    try:
        from ..finishing import finish_body, finish_motion
    except ImportError:
        return None
    if sole_y is None:
        from ..body.asset import load_body
        from ..paths import BODY
        _, sole_y = finish_body(load_body(BODY))

    def finish(frames, step_starts, trans_lens, rest_joints, parents, options):
        out, _ = finish_motion(frames, rest_joints, float(sole_y), list(zip(step_starts, trans_lens)), **stages)
        return out
    return finish
