"""Bounded JSON at the boundary: depth, digits and characters checked before anything recurses.

Every JSON file the tools read (a scene, a plan, a plan on standard input) goes through
:func:`loads` or :func:`read`, and every value handed over in-process can be checked with
:func:`check_value` (a model's output and an HTTP envelope go through
``planners/llm/strict_json.py``, with the same depth bound). The bounds, and why:

* nesting depth at most :data:`MAX_DEPTH` (32, the bound model output has too): the parser,
  the JSON-Schema validators and every walker recurse, so a document 10,000 levels deep
  would end in ``RecursionError``; the depth is measured on the text, without recursing,
  before the parser runs (a scene needs 4 levels, a plan 4);
* integers of at most 4,300 digits (Python's own bound on int/str conversion): a longer one
  is an :class:`InputError`, not a ``ValueError``;
* no NUL, no other control character (U+0000–U+001F except tab, newline and carriage
  return; U+007F–U+009F) and no lone surrogate in any string or key (:func:`bad_text`):
  clingo's C parser stops at a NUL, and a lone surrogate cannot be written out as UTF-8.

* at most :data:`MAX_INPUT_BYTES` (64 MiB) read from any one file or from standard input
  (:func:`read_capped`): ``facts /dev/zero`` or an endless pipe would otherwise be read until
  memory runs out; one byte past the cap, reading stops and the input is refused, so the
  work done is bounded by the cap whatever the input's size (a 10,000-object scene with
  300,000 relations is about 25 MB).

NaN and Infinity are parsed (a scene may carry a NaN depth, which the motion layer reports
as ``bad_depth``); each reader that needs a finite number checks it (:func:`non_finite`).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO, TypeAlias, cast

from agrilogic.errors import InputError

#: Any value a JSON document can hold, as :func:`json.loads` builds it (NaN and Infinity are floats).
JsonValue: TypeAlias = "None | bool | int | float | str | list[JsonValue] | dict[str, JsonValue]"
#: A JSON object.
JsonObject: TypeAlias = "dict[str, JsonValue]"

#: Deepest nesting of arrays and objects a document may have [levels].
MAX_DEPTH = 32
#: Largest JSON input read from one file or from standard input [bytes].
MAX_INPUT_BYTES = 64 * 2**20
_READ_CHUNK = 1024 * 1024
_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.S)
_BRACKET = re.compile(r"[\[\]{}]")
#: Control characters a string may not hold (tab, newline and carriage return are allowed).
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff]")


def text_depth(text: str, limit: int = MAX_DEPTH) -> int:
    """The nesting depth of JSON text (strings skipped), counting no further than ``limit + 1``."""
    depth = deepest = 0
    for m in _BRACKET.finditer(_STRING.sub("", text)):
        if m.group() in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
                if deepest > limit:
                    break
        else:
            depth -= 1
    return deepest


def bad_text(text: str) -> str | None:
    """Why a string may not cross the boundary (a NUL, control character or lone surrogate), or None."""
    m = _CONTROL.search(text)
    if m is None:
        return None
    ch = m.group()
    what = "a NUL character" if ch == "\x00" else (
        "a lone surrogate" if "\ud800" <= ch <= "\udfff" else "a control character")
    return f"contains {what} (U+{ord(ch):04X}) at position {m.start()}"


def as_object(block: Mapping[str, object]) -> JsonObject:
    """A typed JSON block (a ``TypedDict`` of JSON values: ``PlanJson``, ``ViolationJson`` ...) as the
    plain :data:`JsonObject` that output taking any JSON holds (the same object, not a copy). mypy
    never lets a ``TypedDict`` stand for ``dict[str, JsonValue]``, although every value is JSON."""
    return cast("JsonObject", block)


def loads(text: str | bytes, where: str, max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON text within the bounds above.

    Raises:
        InputError: ``where[:line:col]: problem`` for malformed JSON, nesting deeper than
            ``max_depth``, an integer too long to convert, or text that is not UTF-8.
    """
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(where, f"not UTF-8 text (byte 0x{text[exc.start]:02x} at offset {exc.start})") from None
    if text_depth(text, max_depth) > max_depth:
        raise InputError(where, f"JSON nested deeper than {max_depth} levels (the bound on every input)")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{where}:{exc.lineno}:{exc.colno}", f"malformed JSON ({exc.msg})") from None
    except ValueError:  # int("1" * 5000): beyond Python's bound on int/str conversion
        raise InputError(where, "an integer with more than 4,300 digits (the bound on every input)") from None
    except RecursionError:  # cannot happen within max_depth; kept so no input ever escapes as one
        raise InputError(where, "JSON nested too deeply") from None


def read_capped(stream: BinaryIO, where: str, cap_bytes: int | None = None) -> bytes:
    """At most ``cap_bytes`` (default :data:`MAX_INPUT_BYTES`) from ``stream``, read in 1 MiB
    chunks (never all of it at once).

    Raises:
        InputError: the stream holds more than ``cap_bytes`` (reading stops one byte past it).
    """
    cap_bytes = MAX_INPUT_BYTES if cap_bytes is None else cap_bytes
    parts: list[bytes] = []
    size = 0
    while size <= cap_bytes:
        chunk = stream.read(min(_READ_CHUNK, cap_bytes + 1 - size))
        if not chunk:
            return b"".join(parts)
        parts.append(chunk)
        size += len(chunk)
    raise InputError(where, f"more than {cap_bytes // 2**20} MiB (the bound on one input; stopped reading)")


def read(path: str | Path, what: str = "file", max_depth: int = MAX_DEPTH) -> Any:
    """Read a JSON file within the bounds of :func:`loads` and :data:`MAX_INPUT_BYTES`; every
    problem is one InputError."""
    p = Path(path)
    try:
        with p.open("rb") as stream:
            data = read_capped(stream, str(p))
    except FileNotFoundError:
        raise InputError(str(p), f"{what} not found") from None
    except OSError as exc:
        raise InputError(_shown(p), f"cannot read {what} ({exc.strerror or exc})") from None
    return loads(data, str(p), max_depth)


def _shown(p: Path) -> str:
    """A path for a message: as given, or shortened when a component is over the 255-byte limit."""
    text = str(p)
    return text if len(text) <= 300 else text[:200] + " ... " + text[-40:]


def key_path(where: str, key: object) -> str:
    """``where.key`` for a plain key, else ``where['...']`` with the key ASCII-escaped (one line, always)."""
    if isinstance(key, str) and key.isascii() and key.isidentifier():
        return f"{where}.{key}"
    return f"{where}[{ascii(key)}]"


def walk(value: object, path: str = "", max_depth: int = MAX_DEPTH) -> Iterator[tuple[str, object]]:
    """Every (path, item) of a parsed JSON value, each key too (as ``path (key)``), without recursing.

    Raises:
        InputError: the value is nested deeper than ``max_depth``.
    """
    stack: list[tuple[str, object, int]] = [(path, value, 0)]
    while stack:
        where, item, depth = stack.pop()
        yield where, item
        if isinstance(item, dict | list | tuple) and depth >= max_depth:
            raise InputError(where or "<value>", f"JSON nested deeper than {max_depth} levels")
        if isinstance(item, dict):
            for key, sub in reversed(list(item.items())):
                at = key_path(where, key)
                yield f"{at} (key)", key
                stack.append((at, sub, depth + 1))
        elif isinstance(item, list | tuple):
            stack.extend((f"{where}[{k}]", sub, depth + 1) for k, sub in reversed(list(enumerate(item))))


def non_finite(value: object) -> str | None:
    """'NaN' / 'Infinity' / '-Infinity' for a non-finite float, else None."""
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    return None


def _clean(value: object, max_depth: int) -> bool:
    """True when no item of ``value`` is nested deeper than ``max_depth`` and no string or key holds
    what :func:`bad_text` refuses (the same tests as :func:`walk` + :func:`check_value`, no paths)."""
    stack: list[tuple[object, int]] = [(value, 0)]
    search = _CONTROL.search
    while stack:
        item, depth = stack.pop()
        if isinstance(item, str):
            if search(item) is not None:
                return False
        elif isinstance(item, dict):
            if depth >= max_depth:
                return False
            for key, sub in item.items():
                if isinstance(key, str) and search(key) is not None:
                    return False
                stack.append((sub, depth + 1))
        elif isinstance(item, list | tuple):
            if depth >= max_depth:
                return False
            stack.extend((sub, depth + 1) for sub in item)
    return True


def check_value(value: object, where: str, max_depth: int = MAX_DEPTH) -> None:
    """Check an in-process JSON value: depth bound, and no string or key that :func:`bad_text` refuses.

    The common case, a clean value, is checked without building a path per item (a scene holds tens
    of thousands); only a value that fails is walked again by :func:`walk`, whose paths name it.

    Raises:
        InputError: naming the path of the first offending item.
    """
    if _clean(value, max_depth):
        return
    for path, item in walk(value, where, max_depth):
        if isinstance(item, str):
            problem = bad_text(item)
            if problem is not None:
                raise InputError(path, f"string {problem}")
