"""agrilogic.threads: the bound on every thread-count option."""

from __future__ import annotations

import pytest

from agrilogic.errors import InputError
from agrilogic.threads import check_threads, max_threads


def test_a_count_within_the_cpus_passes_and_any_other_is_one_line() -> None:
    bound = max_threads()
    for ok in (None, 1, bound):
        check_threads(ok, "--threads")
    for bad in (0, -1, bound + 1, 100_000, True, 2.0):
        with pytest.raises(InputError, match=rf"^--threads: must be an integer in \[1, {bound}\]"):
            check_threads(bad, "--threads")  # type: ignore[arg-type]
