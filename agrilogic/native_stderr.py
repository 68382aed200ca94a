"""What native libraries write straight to file descriptor 2, kept off the terminal and quotable.

llama.cpp logs while a model loads (below llama-cpp-python's ``verbose=False``), and urdfdom
prints ``Error: ... at line N in .../joint.cpp`` lines before Pinocchio raises on a bad URDF: both
write to descriptor 2 directly, past Python's ``sys.stderr``, so a failure would be several raw lines
instead of one. :func:`quiet_native_stderr` points descriptor 2 at a temporary file for the length of
a block and hands back what was written there, so the one error line can still quote it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field


@dataclass
class NativeLog:
    """What a native library wrote on descriptor 2 inside a :func:`quiet_native_stderr` block."""

    text: str = ""
    lines: list[str] = field(default_factory=list)

    def last(self) -> str:
        """The last non-blank line, or ``""``."""
        return self.lines[-1] if self.lines else ""


@contextlib.contextmanager
def quiet_native_stderr(enabled: bool = True) -> Iterator[NativeLog]:
    """Redirect file descriptor 2 to a temporary file inside the block (when ``enabled``).

    Python's own ``sys.stderr`` is flushed first, so nothing written before the block is lost;
    whatever anything writes on descriptor 2 inside it lands in the returned
    :class:`NativeLog` (filled in when the block ends) instead of the terminal.
    """
    log = NativeLog()
    if not enabled:
        yield log
        return
    with contextlib.suppress(Exception):
        sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield log
        finally:
            with contextlib.suppress(Exception):
                sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            log.text = tmp.read().decode("utf-8", errors="replace")
            log.lines = [line for line in log.text.splitlines() if line.strip()]
