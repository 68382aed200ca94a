"""The command line: the parser (:mod:`agrilogic.cli.parser`), its handlers and the error-to-exit mapping.

``main`` and ``build_parser`` are the entry points; each imports the parser module when it is called,
so a module of this package (an exit code, an argument type) can be imported without the parser.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    """The ``agrilogic`` argument parser (no handler imported; see :mod:`agrilogic.cli.parser`)."""
    from agrilogic.cli.parser import build_parser as build

    return build()


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns its exit code (see :mod:`agrilogic.cli.parser`)."""
    from agrilogic.cli.parser import main as run

    return run(argv)


__all__ = ["build_parser", "main"]
