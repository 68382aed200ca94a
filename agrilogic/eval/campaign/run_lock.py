"""A run directory is written by one campaign at a time: an exclusive ``flock`` on the folder.

Two campaigns started on the same ``--out`` would both run every trial and interleave their
records; the second one is refused in one line instead. The lock is taken on the run
directory itself (no lock file to clean up, none left behind) and held from the check of
``campaign.json`` until the log is sorted; the kernel releases it when the process ends, however
it ends (a kill leaves no stale lock).
"""

from __future__ import annotations

import errno
import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from agrilogic.errors import InputError


@contextmanager
def run_lock(root: Path) -> Iterator[None]:
    """Hold the run directory's lock for the block.

    Raises:
        InputError: another campaign holds it, or the folder cannot be opened.
    """
    try:
        fd = os.open(root, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as exc:
        raise InputError(str(root), f"cannot open the run directory ({exc.strerror or exc})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise InputError(str(root), "another campaign is writing this run directory; wait for it to "
                                 "end (or stop it), or use another --out") from None
            raise InputError(str(root), f"cannot lock the run directory ({exc.strerror or exc})") from None
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock
