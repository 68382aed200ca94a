"""``python -m agrilogic`` and the ``agrilogic`` console script."""

from __future__ import annotations

import sys

from agrilogic.cli import main


def entrypoint() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entrypoint()
