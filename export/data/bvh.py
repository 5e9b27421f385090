"""BVH motion files: parse any hierarchy and channel layout, and run forward kinematics.

Conventions (the usual BVH reading, checked against the Bandai-Namco files):
- Rotation channels compose in the order they are listed, column-vector convention: a joint with
  "Zrotation Xrotation Yrotation" has local rotation R = Rz(a) @ Rx(b) @ Ry(c), angles in degrees.
- A joint's local translation is its OFFSET; a position channel, where present, replaces the offset's
  component on that axis (Bandai-Namco writes 6 channels on every joint, the non-root positions equal
  their offsets, and the root-side positions carry the motion).
- Global rotation G_j = G_parent @ R_j; global position p_j = p_parent + G_parent @ t_j.
- End Sites are kept as offsets of their parent joint (end_sites) but are not joints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

_ROT = {"Xrotation": 0, "Yrotation": 1, "Zrotation": 2}
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


class BvhError(ValueError):
    """A BVH text that cannot be read; the message names the source and the line."""


@dataclass
class Bvh:
    names: list[str]
    parents: np.ndarray  # (J,) int, -1 for the root
    offsets: np.ndarray  # (J, 3) float64
    channels: list[list[str]]  # per joint, in file order
    frame_time: float
    motion: np.ndarray  # (F, C) float64, C = total channel count
    end_sites: dict[int, np.ndarray] = field(default_factory=dict)  # joint -> (3,) offset
    source: str = "<string>"

    @property
    def num_frames(self) -> int:
        return int(self.motion.shape[0])

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def channel_slices(self) -> list[slice]:
        out, k = [], 0
        for ch in self.channels:
            out.append(slice(k, k + len(ch)))
            k += len(ch)
        return out

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"bvh: {self.source}: no joint named {name!r}") from None


def _axis_rotation(axis: int, deg: np.ndarray) -> np.ndarray:
    """(F,) degrees -> (F, 3, 3) rotation about x (0), y (1) or z (2)."""
    a = np.deg2rad(deg)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def parse_bvh(text: str, source: str = "<string>") -> Bvh:
    """Parse a BVH text. Raises BvhError naming `source` and the line at fault."""
    lines = text.splitlines()
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_sites: dict[int, np.ndarray] = {}
    stack: list[int] = []  # open joints; -2 marks an open End Site
    pending: int | None = None  # joint (or -2) whose "{" is expected next
    n = 0

    def fail(msg: str) -> BvhError:
        return BvhError(f"bvh: {source}: line {n + 1}: {msg}")

    while n < len(lines) and lines[n].strip() != "HIERARCHY":
        if lines[n].strip():
            raise fail(f"expected HIERARCHY, found {lines[n].strip()[:40]!r}")
        n += 1
    if n == len(lines):
        raise BvhError(f"bvh: {source}: no HIERARCHY section")
    n += 1
    while n < len(lines):
        tok = lines[n].split()
        if not tok:
            n += 1
            continue
        key = tok[0]
        if key in ("ROOT", "JOINT"):
            if (key == "ROOT") != (not stack):
                raise fail(f"{key} at nesting depth {len(stack)}")
            if key == "ROOT" and names:
                raise fail("a second ROOT (only one skeleton is supported)")
            if len(tok) < 2:
                raise fail(f"{key} without a name")
            parent = stack[-1] if stack else -1
            if parent == -2:
                raise fail("JOINT inside an End Site")
            names.append(" ".join(tok[1:]))
            parents.append(parent)
            offsets.append([0.0, 0.0, 0.0])
            channels.append([])
            pending = len(names) - 1
        elif key == "End":
            if not stack or stack[-1] == -2:
                raise fail("End Site outside a joint")
            pending = -2
        elif key == "{":
            if pending is None:
                raise fail("unexpected '{'")
            stack.append(pending)
            pending = None
        elif key == "}":
            if not stack:
                raise fail("unbalanced '}'")
            stack.pop()
            if not stack:
                n += 1
                break
        elif key == "OFFSET":
            if not stack or len(tok) != 4:
                raise fail("OFFSET needs 3 numbers inside a joint")
            try:
                vals = [float(v) for v in tok[1:]]
            except ValueError:
                raise fail(f"bad OFFSET {' '.join(tok[1:])!r}") from None
            if stack[-1] == -2:
                end_sites[stack[-2]] = np.array(vals)
            else:
                offsets[stack[-1]] = vals
        elif key == "CHANNELS":
            if not stack or stack[-1] == -2:
                raise fail("CHANNELS outside a joint")
            try:
                count = int(tok[1])
            except (IndexError, ValueError):
                raise fail("CHANNELS without a count") from None
            chans = tok[2:]
            if len(chans) != count:
                raise fail(f"CHANNELS says {count} but lists {len(chans)}")
            for c in chans:
                if c not in _ROT and c not in _POS:
                    raise fail(f"unknown channel {c!r}")
            channels[stack[-1]] = chans
        else:
            raise fail(f"unexpected {key!r} in HIERARCHY")
        n += 1
    if stack or not names:
        raise BvhError(f"bvh: {source}: HIERARCHY ends inside a joint or holds no joint")

    while n < len(lines) and not lines[n].strip():
        n += 1
    if n >= len(lines) or lines[n].strip() != "MOTION":
        raise fail("expected MOTION")
    n += 1
    try:
        k, v = lines[n].split(":", 1)
        assert k.strip() == "Frames"
        num_frames = int(v)
        n += 1
        k, v = lines[n].split(":", 1)
        assert k.strip() == "Frame Time"
        frame_time = float(v)
        n += 1
    except (IndexError, ValueError, AssertionError):
        raise fail("expected 'Frames: N' and 'Frame Time: t'") from None
    if num_frames < 0 or not frame_time > 0:
        raise fail(f"bad frame count {num_frames} or frame time {frame_time}")
    num_ch = sum(len(c) for c in channels)
    body = "\n".join(lines[n:])
    try:
        values = np.array(body.split(), dtype=np.float64)
    except ValueError:
        raise BvhError(f"bvh: {source}: MOTION holds a value that is not a number") from None
    if values.size != num_frames * num_ch:
        raise BvhError(
            f"bvh: {source}: MOTION has {values.size} values, expected {num_frames} frames x "
            f"{num_ch} channels = {num_frames * num_ch}"
        )
    if not np.all(np.isfinite(values)):
        raise BvhError(f"bvh: {source}: MOTION holds a non-finite value")
    return Bvh(
        names=names,
        parents=np.array(parents, dtype=np.int64),
        offsets=np.array(offsets, dtype=np.float64),
        channels=channels,
        frame_time=frame_time,
        motion=values.reshape(num_frames, num_ch),  # (F, C)
        end_sites=end_sites,
        source=source,
    )


def local_transforms(bvh: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame local translation (F, J, 3) and local rotation (F, J, 3, 3) of every joint."""
    f, nj = bvh.num_frames, len(bvh.names)
    trans = np.broadcast_to(bvh.offsets, (f, nj, 3)).copy()
    rots = np.broadcast_to(np.eye(3), (f, nj, 3, 3)).copy()
    for j, (sl, chans) in enumerate(zip(bvh.channel_slices(), bvh.channels)):
        vals = bvh.motion[:, sl]  # (F, len(chans))
        r = None
        for k, c in enumerate(chans):
            if c in _POS:
                trans[:, j, _POS[c]] = vals[:, k]
            else:
                m = _axis_rotation(_ROT[c], vals[:, k])
                r = m if r is None else r @ m
        if r is not None:
            rots[:, j] = r
    return trans, rots


def forward_kinematics(
    parents: np.ndarray, trans: np.ndarray, rots: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Local (F,J,3) translations and (F,J,3,3) rotations -> global positions (F,J,3), rotations (F,J,3,3)."""
    glob_r = np.empty_like(rots)
    glob_p = np.empty_like(trans)
    for j, p in enumerate(parents):
        if p < 0:
            glob_r[:, j] = rots[:, j]
            glob_p[:, j] = trans[:, j]
        else:
            if p >= j:
                raise ValueError(f"bvh: parent {p} of joint {j} must come before it")
            glob_r[:, j] = glob_r[:, p] @ rots[:, j]
            glob_p[:, j] = glob_p[:, p] + np.einsum("fab,fb->fa", glob_r[:, p], trans[:, j])
    return glob_p, glob_r


def bvh_fk(bvh: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions (F, J, 3) and rotations (F, J, 3, 3) of a parsed BVH."""
    trans, rots = local_transforms(bvh)
    return forward_kinematics(bvh.parents, trans, rots)


def end_site_positions(bvh: Bvh, glob_p: np.ndarray, glob_r: np.ndarray) -> dict[int, np.ndarray]:
    """World positions (F, 3) of every End Site, keyed by its parent joint."""
    return {
        j: glob_p[:, j] + np.einsum("fab,b->fa", glob_r[:, j], off) for j, off in bvh.end_sites.items()
    }
