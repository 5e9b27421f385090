"""`python -m export.train ...` = `python -m export train ...`: the training command as a module of its
own, so `torchrun --nproc_per_node N -m export.train ...` starts DDP training (docs/training.md)."""

from __future__ import annotations

import sys

from export.training.train import main

if __name__ == "__main__":
    sys.exit(int(main(sys.argv[1:]) or 0))
