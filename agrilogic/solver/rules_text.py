"""What the text of a rules file may hold, checked before clingo reads it.

Rules files (``--rules``) define validity, so they are trusted to say what a valid plan is;
they are not trusted to crash the process, to run code or to read other files. Raises
:class:`~agrilogic.errors.RulesError` with ``file:line`` for each of those.
"""

from __future__ import annotations

import re
from pathlib import Path

from agrilogic.errors import RulesError
from agrilogic.jsonio import bad_text

#: Strings, comments and the directives a rules file may not use, in one left-to-right scan.
_LEXEME = re.compile(r'"(?:[^"\\\n]|\\.)*"|%\*.*?\*%|%[^\n]*|#include\b', re.S)


def check_rules_text(path: Path, display: str) -> None:
    """Raise RulesError unless ``path`` is safe to hand to clingo's parser.

    What clingo must never see: a file name or bytes that are not UTF-8 (its message callback would abort the
    process), a NUL or control character (its parser stops there, silently), and ``#include``
    (it would read a file no one named with --rules)."""
    if (problem := bad_text(str(path))) is not None:  # e.g. a file name that is not UTF-8
        raise RulesError(f"the file name {problem}", ascii(str(path)))
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise RulesError(f"cannot read the rules file ({exc.strerror or exc})", display) from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise RulesError(f"not UTF-8 text (byte 0x{data[exc.start]:02x}); rules files must be UTF-8",
                         f"{display}:{line}") from None
    for n, line_text in enumerate(text.split("\n"), start=1):  # not splitlines(): it splits at \x0b too
        problem = bad_text(line_text)
        if problem is not None:
            raise RulesError(f"the line {problem}", f"{display}:{n}")
    for m in _LEXEME.finditer(text):
        if m.group() == "#include":
            raise RulesError("#include is not allowed in rules files; pass each file with --rules",
                             f"{display}:{text.count(chr(10), 0, m.start()) + 1}")
