"""Strict, bounded JSON for what a model or a model server sends.

Python's ``json`` accepts ``NaN``/``Infinity`` (not JSON, RFC 8259), turns ``1e999`` into an
infinite float, raises ``ValueError`` (not ``JSONDecodeError``) for an integer over 4,300
digits and ``RecursionError`` for deep nesting.  Any of those in a model's output used to end
the planner with an internal error, and a record holding one could not be written to a
campaign log.  :func:`loads` turns each into :class:`JsonRejected`, a ``ValueError`` with a
one-line reason, and bounds the nesting depth (a plan is 4 levels deep).
"""

from __future__ import annotations

import json
import math
from typing import Any

from agrilogic.jsonio import MAX_DEPTH  # one depth bound for every input (32; a plan needs 4)


class JsonRejected(ValueError):
    """Text that is not strict JSON, or JSON beyond the bounds; ``str()`` is the reason."""


def _constant(name: str) -> Any:
    raise JsonRejected(f"{name} is not a JSON number")


def _float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise JsonRejected(f"the number {text[:20]}{'...' if len(text) > 20 else ''} is out of range")
    return value


def depth(value: Any, limit: int) -> int:
    """Nesting depth of a parsed value (a scalar is 0), counted up to ``limit + 1`` at most."""
    deepest = 0
    stack: list[tuple[Any, int]] = [(value, 0)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, dict):
            children: Any = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        level += 1
        deepest = max(deepest, level)
        if deepest > limit:
            return deepest
        stack.extend((child, level) for child in children)
    return deepest


def loads(text: str | bytes, max_depth: int = MAX_DEPTH) -> Any:
    """Parse strict JSON.

    Raises:
        json.JSONDecodeError: not JSON at all (its position is in the exception).
        JsonRejected: ``NaN``/``Infinity``, a number out of range (an infinite float or an
            integer over Python's 4,300-digit bound), or nesting deeper than ``max_depth``.
    """
    try:
        value = json.loads(text, parse_constant=_constant, parse_float=_float)
    except RecursionError:
        raise JsonRejected(f"nested deeper than {max_depth} levels") from None
    except json.JSONDecodeError:
        raise
    except JsonRejected:
        raise
    except UnicodeDecodeError as exc:
        raise JsonRejected(f"not UTF-8 text (byte {exc.start})") from None
    except ValueError:  # int("1" * 5000): Python's bound on int/str conversion
        raise JsonRejected("a number has more than 4300 digits") from None
    if depth(value, max_depth) > max_depth:
        raise JsonRejected(f"nested deeper than {max_depth} levels")
    return value
