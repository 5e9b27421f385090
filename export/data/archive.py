"""Read the Bandai-Namco .tar.xz archives in place (streamed; nothing is extracted to disk)."""

from __future__ import annotations

import json
import re
import tarfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .bvh import Bvh, BvhError, parse_bvh

ARCHIVES = {1: "Bandai-Namco-Research-Motiondataset-1.tar.xz", 2: "Bandai-Namco-Research-Motiondataset-2.tar.xz"}
_NAME = re.compile(r"^dataset-(\d)_(.+)_([^_]+)_(\d+)$")


@dataclass
class Clip:
    name: str  # file stem, e.g. dataset-2_wave-left-hand_normal_003
    dataset: int
    content: str
    style: str
    number: int
    bvh: Bvh  # motion kept as float32 to save memory


@dataclass
class ArchiveReport:
    clips: int = 0
    frames_30fps: int = 0
    broken: list = None  # [(name, reason)]
    label_mismatch: list = None  # [(name, json labels, name labels)]


def _labels(text: str, dataset: int) -> list[str]:
    prefix = f"dataset-{dataset}_"
    return [ln.strip()[len(prefix):] if ln.strip().startswith(prefix) else ln.strip()
            for ln in text.splitlines() if ln.strip()]


def read_archive(path: str | Path, dataset: int) -> tuple[list[Clip], ArchiveReport]:
    """Every clip of one archive, sorted by name. Broken BVH files are reported and skipped."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"archive: no archive at {path}")
    bvhs: dict[str, bytes] = {}
    metas: dict[str, dict] = {}
    cfg: dict[str, list[str]] = {}
    with tarfile.open(path, "r:xz") as tar:
        for m in tar:
            if not m.isfile():
                continue
            base = m.name.rsplit("/", 1)[-1]
            if m.name.endswith(".bvh"):
                bvhs[base[:-4]] = tar.extractfile(m).read()
            elif "/data/" in m.name and m.name.endswith(".json"):
                metas[base[:-5]] = json.loads(tar.extractfile(m).read())
            elif base in ("content_label.txt", "style_label.txt"):
                cfg[base] = _labels(tar.extractfile(m).read().decode(), dataset)
    if set(cfg) != {"content_label.txt", "style_label.txt"}:
        raise ValueError(f"archive: {path.name} lacks cfg/content_label.txt or cfg/style_label.txt")
    rep = ArchiveReport(broken=[], label_mismatch=[])
    clips: list[Clip] = []
    for stem in sorted(bvhs):
        mt = _NAME.match(stem)
        try:
            if not mt or int(mt.group(1)) != dataset:
                raise BvhError(f"archive: unexpected file name {stem!r}")
            bvh = parse_bvh(bvhs[stem].decode("utf-8", errors="strict"), stem)
        except (BvhError, UnicodeDecodeError) as e:
            rep.broken.append((stem, str(e)))
            continue
        content, style, number = mt.group(2), mt.group(3), int(mt.group(4))
        meta = metas.get(stem)
        if meta is not None:
            jc, js = cfg["content_label.txt"][meta["content"]], cfg["style_label.txt"][meta["style"]]
            if (jc, js) != (content, style):
                rep.label_mismatch.append((stem, [jc, js], [content, style]))
        bvh.motion = bvh.motion.astype(np.float32)
        clips.append(Clip(stem, dataset, content, style, number, bvh))
        rep.clips += 1
        rep.frames_30fps += bvh.num_frames
        del bvhs[stem]
    return clips, rep
