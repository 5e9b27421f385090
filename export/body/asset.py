"""Read and write the body asset format `body.bin` (docs/contracts.md, "Body asset").

Layout (little-endian): b"MABD", uint32 version = 1, uint32 header length H, H bytes of UTF-8 JSON
(space-padded to a multiple of 4), then the data block; buffer offsets are relative to the data block.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

MAGIC = b"MABD"
VERSION = 1
FORMAT = "multiact-body"
NUM_JOINTS = 52
INFLUENCES = 4

# name -> (dtype, trailing shape); N = vertices, F = faces
_BUFFERS = {
    "positions": (np.float32, 3),
    "normals": (np.float32, 3),
    "faces": (np.uint32, 3),
    "skin_indices": (np.uint16, INFLUENCES),
    "skin_weights": (np.float32, INFLUENCES),
}
_DTYPE_NAMES = {np.dtype(np.float32): "float32", np.dtype(np.uint32): "uint32", np.dtype(np.uint16): "uint16"}


@dataclass
class BodyAsset:
    joint_names: list[str]
    parents: list[int]
    rest_joints: np.ndarray      # (52, 3) float32, body frame, pelvis at origin
    positions: np.ndarray        # (N, 3) float32 rest T-pose
    normals: np.ndarray          # (N, 3) float32 unit outward
    faces: np.ndarray            # (F, 3) uint32, counter-clockwise seen from outside
    skin_indices: np.ndarray     # (N, 4) uint16
    skin_weights: np.ndarray     # (N, 4) float32, rows sum to 1
    header: dict = field(default_factory=dict)
    posedirs: np.ndarray | None = None  # (N*3, 459) float32, SMPL-H only

    @property
    def name(self) -> str:
        return str(self.header.get("name", ""))


def _fail(msg: str) -> None:
    raise ValueError(f"bodyasset: {msg}")


def validate(body: BodyAsset) -> None:
    """Check shapes, ranges and weights; raises ValueError naming the field at fault."""
    if len(body.joint_names) != NUM_JOINTS or len(body.parents) != NUM_JOINTS:
        _fail(f"expected {NUM_JOINTS} joint names and parents, got {len(body.joint_names)} and {len(body.parents)}")
    if body.rest_joints.shape != (NUM_JOINTS, 3):
        _fail(f"rest_joints must be (52, 3), got {body.rest_joints.shape}")
    n = body.positions.shape[0]
    for name, (_, width) in _BUFFERS.items():
        arr = getattr(body, name)
        if arr.ndim != 2 or arr.shape[1] != width:
            _fail(f"{name} must be (*, {width}), got {arr.shape}")
        if name != "faces" and arr.shape[0] != n:
            _fail(f"{name} has {arr.shape[0]} rows, positions has {n}")
        if not np.all(np.isfinite(arr.astype(np.float64))):
            _fail(f"{name} contains non-finite values")
    if body.faces.size and int(body.faces.max()) >= n:
        _fail(f"faces index {int(body.faces.max())} out of range for {n} vertices")
    if body.skin_indices.size and int(body.skin_indices.max()) >= NUM_JOINTS:
        _fail(f"skin_indices value {int(body.skin_indices.max())} out of range [0, 52)")
    if (body.skin_weights < 0).any():
        _fail("skin_weights has negative entries")
    err = np.abs(body.skin_weights.astype(np.float64).sum(1) - 1.0).max() if n else 0.0
    if err > 1e-5:
        _fail(f"skin_weights rows must sum to 1 (max error {err:.3g})")
    if body.posedirs is not None and body.posedirs.shape != (n * 3, 459):
        _fail(f"posedirs must be ({n * 3}, 459), got {body.posedirs.shape}")


def write_body(path: str | Path, body: BodyAsset) -> bytes:
    """Write body to path; header fields other than the computed ones come from body.header.

    Returns the bytes written.
    """
    arrays = {name: np.ascontiguousarray(getattr(body, name), dtype=dt) for name, (dt, _) in _BUFFERS.items()}
    body = BodyAsset(**{**body.__dict__, **arrays,
                        "rest_joints": np.asarray(body.rest_joints, dtype=np.float32)})
    validate(body)
    if body.posedirs is not None:
        arrays["posedirs"] = np.ascontiguousarray(body.posedirs, dtype=np.float32)
    buffers, chunks, offset = {}, [], 0
    for name, arr in arrays.items():
        raw = arr.astype(arr.dtype.newbyteorder("<"), copy=False).tobytes()
        buffers[name] = {"offset": offset, "byte_length": len(raw), "dtype": _DTYPE_NAMES[arr.dtype],
                         "shape": list(arr.shape)}
        pad = (-len(raw)) % 4
        chunks.append(raw + b"\0" * pad)
        offset += len(raw) + pad
    header = dict(body.header)
    header.update({
        "format": FORMAT, "version": VERSION,
        "name": header.get("name", "body"),
        "joint_names": list(body.joint_names), "parents": [int(p) for p in body.parents],
        "rest_joints": [[float(v) for v in row] for row in body.rest_joints],
        "num_vertices": int(body.positions.shape[0]), "num_faces": int(body.faces.shape[0]),
        "influences": INFLUENCES, "units": "m", "up": "+Y", "forward": "+Z",
        "buffers": buffers,
    })
    for key in ("source", "license", "notice"):
        if key not in header:
            _fail(f"header needs {key!r}")
    text = json.dumps(header, ensure_ascii=False, separators=(",", ":")).encode("utf-8")
    text += b" " * ((-len(text)) % 4)
    data = MAGIC + struct.pack("<II", VERSION, len(text)) + text + b"".join(chunks)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_bytes(data)
    return data


def parse_body(data: bytes, where: str = "<bytes>") -> BodyAsset:
    if len(data) < 12 or data[:4] != MAGIC:
        _fail(f"{where}: not a body asset (magic {data[:4]!r}, expected {MAGIC!r})")
    version, hlen = struct.unpack("<II", data[4:12])
    if version != VERSION:
        _fail(f"{where}: unsupported version {version}, expected {VERSION}")
    if 12 + hlen > len(data):
        _fail(f"{where}: header length {hlen} exceeds file size {len(data)}")
    header = json.loads(data[12:12 + hlen].decode("utf-8"))
    if header.get("format") != FORMAT:
        _fail(f"{where}: header format {header.get('format')!r}, expected {FORMAT!r}")
    base = 12 + hlen
    arrays = {}
    for name, spec in header["buffers"].items():
        dt = np.dtype(spec["dtype"]).newbyteorder("<")
        start, length = base + int(spec["offset"]), int(spec["byte_length"])
        if start + length > len(data):
            _fail(f"{where}: buffer {name} [{start}, {start + length}) exceeds file size {len(data)}")
        arr = np.frombuffer(data, dtype=dt, count=length // dt.itemsize, offset=start)
        arrays[name] = arr.reshape(spec["shape"]).astype(dt.newbyteorder("="))
    missing = [n for n in _BUFFERS if n not in arrays]
    if missing:
        _fail(f"{where}: missing buffers {missing}")
    body = BodyAsset(
        joint_names=list(header["joint_names"]), parents=[int(p) for p in header["parents"]],
        rest_joints=np.asarray(header["rest_joints"], dtype=np.float32),
        positions=arrays["positions"], normals=arrays["normals"], faces=arrays["faces"],
        skin_indices=arrays["skin_indices"], skin_weights=arrays["skin_weights"],
        header=header, posedirs=arrays.get("posedirs"))
    validate(body)
    return body


def load_body(path: str | Path) -> BodyAsset:
    """Load and validate a body.bin file."""
    p = Path(path)
    if not p.exists():
        _fail(f"no body asset at {p}")
    return parse_body(p.read_bytes(), str(p))
