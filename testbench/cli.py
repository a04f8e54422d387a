"""The ``testbench`` command line (placeholder entry point until the CLI module lands)."""

from __future__ import annotations

import sys


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``testbench`` console script."""
    del argv
    sys.stderr.write("testbench: command line not yet assembled\n")
    return 2
