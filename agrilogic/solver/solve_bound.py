"""A wall-clock bound on each clingo call (``--solve-timeout``), kept by a watchdog thread.

Every grounding and every solve runs where it always ran, on the caller's thread; a watchdog
thread checks the armed deadlines every :data:`POLL_S` seconds:

* a solve past its bound is interrupted (``Control.interrupt``, which clingo allows from any
  thread) and :class:`~agrilogic.errors.SolveTimeout` is raised when it returns;
* a grounding cannot be interrupted, from inside or outside (clingo 5.8), and a runaway one
  (``n(0). n(X+1) :- n(X).``, ``n(1..1000000000).``) takes ~100 MB/s until memory runs out. So
  when a grounding passes its bound the watchdog writes the same one-line error to stderr —
  naming the program part being grounded — and ends the process with exit code 2. That is the
  only way to get the memory back; a library caller's process ends the same way.

Arming and disarming cost a lock and a dictionary entry (no thread hand-over; measured in
``benchmarks/bench_solve_bound.py``).
"""

from __future__ import annotations

import contextlib
import itertools
import os
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from agrilogic.cli.exit_codes import error_line
from agrilogic.errors import SolveTimeout

T = TypeVar("T")
#: The default bound on one grounding or one solve [s]: well above the 1,000-object scenes of
#: BENCHMARKS.md (≈0.4 s to plan, ≈1 s for a minimal core; a 10,000-object scene with 20,000
#: relations plans in ≈11 s), well below the ~100 MB/s at which a runaway grounding eats memory.
DEFAULT_SOLVE_TIMEOUT_S = 30.0
#: How often the watchdog looks at the deadlines [s] (the bound's resolution).
POLL_S = 0.05
#: How long an interrupted solve may take to return before it counts as a runaway [s].
INTERRUPT_GRACE_S = 5.0
#: The exit code of a process ended by a runaway grounding (unusable input).
EXIT_CODE = 2


@dataclass
class _Armed:
    deadline: float
    timeout_s: float
    what: str
    interrupt: Callable[[], None] | None
    fired: bool = False


def _end_process(error: SolveTimeout) -> None:
    """The default reaction to a grounding past its bound: one line on stderr, exit 2."""
    with contextlib.suppress(OSError, ValueError):  # a closed or broken stdout: the error still goes out
        sys.stdout.flush()
    os.write(2, f"{error_line(error)}\n".encode("utf-8", "replace"))
    os._exit(EXIT_CODE)


class _Watchdog:
    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.armed: dict[int, _Armed] = {}
        self.tokens = itertools.count()
        self.on_runaway: Callable[[SolveTimeout], None] = _end_process
        self.thread = threading.Thread(target=self._loop, name="agrilogic-solve-watchdog", daemon=True)
        self.thread.start()

    def arm(self, timeout_s: float, what: str, interrupt: Callable[[], None] | None) -> int:
        with self.lock:
            token = next(self.tokens)
            self.armed[token] = _Armed(time.monotonic() + timeout_s, timeout_s, what, interrupt)
        return token

    def disarm(self, token: int) -> bool:
        """Forget the call; whether its bound passed."""
        with self.lock:
            return self.armed.pop(token).fired

    def _loop(self) -> None:
        while True:
            time.sleep(POLL_S)
            now = time.monotonic()
            runaway: _Armed | None = None
            with self.lock:
                for entry in self.armed.values():
                    if now < entry.deadline:
                        continue
                    if entry.interrupt is not None and not entry.fired:
                        entry.fired = True
                        entry.interrupt()  # the solve returns soon; the caller raises SolveTimeout
                        entry.deadline = now + INTERRUPT_GRACE_S
                    else:
                        runaway = entry
            if runaway is not None:
                self.on_runaway(SolveTimeout(runaway.what, runaway.timeout_s))
                with self.lock:  # a handler that returned (tests): do not report it again
                    runaway.deadline = float("inf")


_dog: _Watchdog | None = None
_start = threading.Lock()


def watchdog() -> _Watchdog:
    """The process's watchdog, started on first use."""
    global _dog
    with _start:
        if _dog is None:
            _dog = _Watchdog()
        return _dog


def bounded(fn: Callable[[], T], timeout_s: float | None, what: str,
            interrupt: Callable[[], None] | None = None) -> T:
    """``fn()`` under a wall-clock bound of ``timeout_s`` seconds.

    Args:
        fn: the clingo call (a grounding, or a whole solve with its model loop).
        timeout_s: the bound [s]; None runs ``fn`` unbounded.
        what: what is running, for the message ("grounding the planner program (part base ...)").
        interrupt: stops ``fn`` early (``Control.interrupt`` for a solve). None (a grounding):
            past the bound the process ends with one line on stderr and exit code 2.

    Raises:
        SolveTimeout: an interruptible call passed its bound; whatever ``fn`` raises otherwise.
    """
    if timeout_s is None:
        return fn()
    dog = watchdog()
    token = dog.arm(timeout_s, what, interrupt)
    try:
        result = fn()
    except BaseException:
        if dog.disarm(token):  # interrupted past the bound: that is what went wrong
            raise SolveTimeout(what, timeout_s) from None
        raise
    if dog.disarm(token):
        raise SolveTimeout(what, timeout_s)
    return result
