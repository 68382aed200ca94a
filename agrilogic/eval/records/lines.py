"""One line of ``trials.jsonl`` read strictly: the one reader of campaign records.

``agrilogic report`` (:func:`agrilogic.eval.records.log.load_campaign`), a campaign's resume
(:meth:`agrilogic.eval.records.log_writer.TrialLog.records`) and the replays all read a log
through :func:`parse_record`, so a hand-edited line (``[]``, ``"hello"``, a string ``config``,
nesting 10,000 deep, ``NaN``, a 5,000-digit integer) is the same one-line
:class:`~agrilogic.errors.InputError` (``file:line: problem``, exit 2) wherever it is read.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import NoReturn, cast

import fastjsonschema

from agrilogic import jsonio
from agrilogic.errors import InputError
from agrilogic.eval.records.trial_json import TrialJson


@lru_cache(maxsize=1)
def trial_schema() -> jsonio.JsonObject:
    """The published per-trial record schema."""
    text = resources.files("agrilogic").joinpath("schemas/trial.schema.json").read_text(encoding="utf-8")
    schema: jsonio.JsonObject = json.loads(text)
    return schema


@lru_cache(maxsize=1)
def record_validator() -> Callable[[object], object]:
    """The compiled check of one record against :func:`trial_schema` (raises on the first error)."""
    return fastjsonschema.compile(trial_schema())


def _no_constant(name: str) -> NoReturn:
    raise ValueError(f"{name} is not a JSON number (a record never holds one)")


def parse_record(line: str | bytes, where: str) -> TrialJson:
    """One log line -> one schema-valid record.

    Raises:
        InputError: ``where: problem`` for text that is not UTF-8, nesting deeper than
            :data:`agrilogic.jsonio.MAX_DEPTH`, malformed JSON, NaN or Infinity, an integer of
            more than 4,300 digits, a lone surrogate (``"\\ud800"``: no report could write it), or a
            value that is not a trial record (the schema's message).
    """
    if isinstance(line, bytes):
        try:
            line = line.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(where, f"not UTF-8 text (byte {exc.start})") from None
    if jsonio.text_depth(line) > jsonio.MAX_DEPTH:
        raise InputError(where, f"not JSON (nested deeper than {jsonio.MAX_DEPTH} levels)")
    try:
        raw = json.loads(line, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise InputError(where, f"not JSON ({exc.msg} at column {exc.colno})") from None
    except ValueError as exc:  # NaN/Infinity, or an integer beyond Python's 4,300-digit bound
        problem = str(exc) if "JSON number" in str(exc) else "an integer with more than 4,300 digits"
        raise InputError(where, f"not JSON ({problem})") from None
    except RecursionError:  # cannot happen within MAX_DEPTH; kept so no line escapes as one
        raise InputError(where, "not JSON (nested too deeply)") from None
    if not isinstance(raw, dict):
        raise InputError(where, f"not a trial record (a JSON {type(raw).__name__}, not an object)")
    if "\\ud" in line.lower():  # only a \u escape makes a lone surrogate (the text itself is UTF-8)
        for path, item in jsonio.walk(raw, ""):
            if isinstance(item, str) and any("\ud800" <= ch <= "\udfff" for ch in item):
                raise InputError(where, f"not a trial record ({path.lstrip('.') or 'a string'} holds a lone "
                                        "surrogate, which cannot be written out as UTF-8)")
    try:
        return schema_checked(raw)
    except fastjsonschema.JsonSchemaException as exc:
        raise InputError(where, f"not a trial record ({exc})") from None


def schema_checked(value: object) -> TrialJson:
    """``value``, which passed the published schema, as the typed record it then is (the
    schema check is the narrowing: :mod:`agrilogic.eval.records.trial_json`).

    Raises:
        fastjsonschema.JsonSchemaException: ``value`` is not a trial record.
    """
    record_validator()(value)
    return cast("TrialJson", value)


def read_lines(path: Path) -> Iterator[tuple[int, str]]:
    """(line number, text) of every non-empty line of a log file.

    Raises:
        InputError: the file cannot be read, or is not UTF-8.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(str(path), f"not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise InputError(str(path), f"cannot read the campaign log ({exc.strerror or exc})") from None
    # split at "\n" alone: a record's text may hold U+2028 or U+0085, which splitlines() breaks at
    for n, line in enumerate(text.split("\n"), start=1):
        if line.strip():
            yield n, line


def read_records(path: Path) -> list[tuple[int, TrialJson]]:
    """(line number, record) of every record of a log file, each through :func:`parse_record`."""
    return [(n, parse_record(line, f"{path}:{n}")) for n, line in read_lines(path)]
