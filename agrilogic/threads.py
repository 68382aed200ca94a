"""The bound on a thread-count option: the CPUs this process may run on.

More threads than cores only slows a command down (ggml's threads spin-wait: ``--llm-threads 4096``
drove the load average past 1,000), and torch's OpenMP pool crashes the process outright on a
large count (``sgg predict --threads 100000`` was a segmentation fault, exit 139). Every
thread-count option (``--llm-threads``, ``sgg ... --threads``, ``bag plan --threads``) is checked
here before any thread starts; a count above the bound is unusable input, one line, exit 2.
"""

from __future__ import annotations

import os

from agrilogic.errors import InputError


def max_threads() -> int:
    """The most threads one process may use: the CPUs it may run on (its affinity mask on Linux)."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except (AttributeError, OSError):  # not on Linux
        return max(os.cpu_count() or 1, 1)


def check_threads(threads: int | None, where: str) -> None:
    """Raise :class:`InputError` unless ``threads`` is None (the default) or in [1, :func:`max_threads`]."""
    if threads is None:
        return
    bound = max_threads()
    if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= bound:
        raise InputError(where, f"must be an integer in [1, {bound}] (the CPUs of this machine), got {threads!r}")
