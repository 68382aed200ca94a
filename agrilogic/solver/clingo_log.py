"""clingo's messages, collected while it parses, grounds or solves, and turned into RulesError.

clingo reports a problem twice: a message to the logger callback, with the file and line, and a
bare ``RuntimeError`` from the call. :class:`ClingoLog` keeps the messages so the error can name
``file:line`` — in the name the user knows the file by (``asp/verify/...`` or their ``--rules``
path), not clingo's absolute path.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Mapping
from contextlib import contextmanager

import clingo

from agrilogic.errors import RulesError

_MSG_LOC = re.compile(
    r"^(?P<file>.*?):(?P<line>\d+):(?P<col>\d+)(?:-\d+(?::\d+)?)?: (?P<kind>error|warning|info): (?P<text>.*)$", re.S
)


class ClingoLog:
    """Collects clingo's messages so errors can be reported with file:line.

    Args:
        names: clingo's path of each file -> how messages name it.
    """

    def __init__(self, names: Mapping[str, str]) -> None:
        self.names = names
        self.errors: list[tuple[str | None, str]] = []

    def __call__(self, code: clingo.MessageCode, message: str) -> None:
        first = message.strip().splitlines()[0] if message.strip() else message
        m = _MSG_LOC.match(first)
        if m is None:
            if "error" in first:
                self.errors.append((None, first))
            return
        if m.group("kind") != "error":
            return
        file = self.names.get(m.group("file"), m.group("file"))
        self.errors.append((f"{file}:{m.group('line')}", m.group("text").strip()))

    @contextmanager
    def guard(self, fallback: str) -> Iterator[None]:
        """Turn a clingo RuntimeError inside the block into RulesError with file:line."""
        try:
            yield
        except RuntimeError:
            self.raise_first(fallback)

    def raise_first(self, fallback: str) -> None:
        """Raise the first error clingo reported (``fallback`` when it reported none)."""
        if self.errors:
            loc, text = self.errors[0]
            raise RulesError(text, loc)
        raise RulesError(fallback)
