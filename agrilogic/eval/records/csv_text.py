"""A CSV file read as bounded text: UTF-8 only, no control characters, no oversized cell.

The per-trial table (:func:`agrilogic.eval.records.table.load_table`) comes from outside, often
from a spreadsheet: a binary file, a UTF-16 export or a 200 KB cell must be one
:class:`~agrilogic.errors.InputError` naming the file and line, never a ``csv.Error`` or a
``UnicodeDecodeError``.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterator
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.jsonio import bad_text

#: Longest cell accepted [characters] (the csv module's own limit, 128 KiB, is refused too).
MAX_CELL_CHARS = 1024
_BOMS_UTF16 = (b"\xff\xfe", b"\xfe\xff")


def decode(path: Path) -> str:
    """The file as text (UTF-8, an optional BOM dropped).

    Raises:
        InputError: unreadable, or not UTF-8 (``file:line``; a UTF-16 file is named as one).
    """
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(str(path), f"cannot read the table ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        hint = " (a UTF-16 file? save it as UTF-8)" if data[:2] in _BOMS_UTF16 else ""
        raise InputError(f"{path}:{line}", f"not UTF-8 text (byte 0x{data[exc.start]:02x}){hint}") from None


def read_rows(path: Path) -> Iterator[tuple[int, list[str]]]:
    """(line number, cells) of every CSV row; a cell may span lines inside quotes.

    Raises:
        InputError: ``file:line: problem`` for text that is not UTF-8, malformed CSV, a cell
            with a NUL or control character (tab, newline and carriage return excepted), or a
            cell over :data:`MAX_CELL_CHARS`.
    """
    reader = csv.reader(io.StringIO(decode(path), newline=""))
    while True:
        try:
            cells = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            raise InputError(f"{path}:{reader.line_num}", f"malformed CSV ({exc})") from None
        for k, cell in enumerate(cells, start=1):
            problem = bad_text(cell)
            if problem is None and len(cell) > MAX_CELL_CHARS:
                problem = f"is longer than {MAX_CELL_CHARS} characters"
            if problem is not None:
                raise InputError(f"{path}:{reader.line_num}", f"cell {k} {problem}")
        yield reader.line_num, cells
