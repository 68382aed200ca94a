"""SIGTERM and SIGHUP end a campaign the way Ctrl-C does.

A terminal's Ctrl-C sends SIGINT to the whole process group: the campaign's workers stop with
it and Python raises :class:`KeyboardInterrupt` in the campaign. ``kill PID``, a closed terminal
(SIGHUP) or a job scheduler (SIGTERM) reach the campaign process alone; by default it would die
on the spot and leave its worker processes running their trials. Inside :func:`as_interrupt`
both signals raise :class:`Terminated` (a :class:`KeyboardInterrupt`) instead, so the same path
runs: the executor stops its workers, the log keeps every record written, the command prints
one line and exits 130, and the same command resumes.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from types import FrameType

#: The signals handled like SIGINT.
SIGNALS = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)


class Terminated(KeyboardInterrupt):
    """The campaign received SIGTERM or SIGHUP (``signum``)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _raise(signum: int, _frame: FrameType | None) -> None:
    raise Terminated(signum)


@contextmanager
def as_interrupt() -> Iterator[None]:
    """Within the block, SIGTERM and SIGHUP raise :class:`Terminated`; the previous handlers
    come back afterwards. A no-op outside the main thread (Python's signal rule)."""
    previous: dict[int, Callable[[int, FrameType | None], object] | int | None] = {}
    try:
        for s in SIGNALS:
            previous[s] = signal.signal(s, _raise)
    except ValueError:  # not the main thread: leave the handlers alone
        pass
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
