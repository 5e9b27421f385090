"""Shared pytest helpers for export/ tests: repo paths and seeded random rotations/frames."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from export.geometry import frame, rotations  # noqa: E402


@pytest.fixture(scope="module")
def one_thread():
    """2 shared cores: torch's default thread pool oversubscribes them (20x slower steps). Modules
    that train or export models use it with `pytestmark = pytest.mark.usefixtures("one_thread")`."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


@pytest.fixture
def repo_root() -> Path:
    return REPO


@pytest.fixture
def gen() -> torch.Generator:
    return torch.Generator().manual_seed(1234)


def random_rotations(g: torch.Generator, shape: tuple[int, ...], dtype=torch.float64) -> torch.Tensor:
    """Uniform random rotation matrices shape + (3, 3) (normalised Gaussian quaternions)."""
    q = torch.randn(tuple(shape) + (4,), generator=g, dtype=dtype)
    return rotations.quaternion_to_matrix(q / q.norm(dim=-1, keepdim=True))


def random_frames(g: torch.Generator, shape: tuple[int, ...], dtype=torch.float64) -> torch.Tensor:
    """Random valid frames shape + (315,): random rotations, translations in [-2, 2]."""
    mats = random_rotations(g, tuple(shape) + (52,), dtype)
    trans = 4.0 * torch.rand(tuple(shape) + (3,), generator=g, dtype=dtype) - 2.0
    return frame.pack(mats, trans)
