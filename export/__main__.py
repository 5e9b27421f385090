"""`python -m export <command>`: see export/cli.py (`python -m export --help` lists the commands)."""

import sys

from export.cli import main

if __name__ == "__main__":  # not when multiprocessing's spawn re-imports this module in a worker
    sys.exit(main())
