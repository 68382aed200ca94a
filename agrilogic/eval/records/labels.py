"""Planner labels and other text read from a run log, made safe where they go: a file name, a terminal.

A run log is data someone may have edited or sent: its ``config.label`` (``rules``, ``asp``,
``llm-free`` when the campaign wrote it) can hold ``../../other_run``, an absolute path, a
NUL or an escape sequence. Every place a label becomes part of a path goes through
:func:`file_label` (the campaign's per-planner views, the report's folder and plot names),
and every label or log text printed on a terminal through :func:`shown`.
"""

from __future__ import annotations

import hashlib
import re

#: Longest file-name component a label becomes [characters] (file systems allow 255 bytes).
MAX_FILE_LABEL = 64
_UNSAFE = re.compile(r"[^A-Za-z0-9_.+-]")
#: Characters a terminal would act on (C0 and C1 controls, DEL) and lone surrogates.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\ud800-\udfff]")


def file_label(label: str) -> str:
    """``label`` as one safe file-name component: only ``A-Z a-z 0-9 _ . + -`` (anything else
    becomes ``_``), never empty, never starting with ``.`` (so never ``.`` or ``..``), and at
    most :data:`MAX_FILE_LABEL` characters (a longer label keeps its start and a digest of the
    whole). Labels the campaign writes (``rules``, ``llm-free``) come back unchanged."""
    safe = _UNSAFE.sub("_", label)
    if not safe or safe.startswith("."):
        safe = "_" + safe
    if len(safe) > MAX_FILE_LABEL:
        digest = hashlib.sha256(label.encode("utf-8", "surrogatepass")).hexdigest()[:12]
        safe = f"{safe[:MAX_FILE_LABEL - 13]}-{digest}"
    return safe


def shown(text: object) -> str:
    """``text`` for a terminal line: every control character (ESC, BEL, NUL, newline, C1 ...) and
    lone surrogate written as a visible escape (``\\x1b``, ``\\n``), everything else unchanged."""
    return _CONTROL.sub(lambda m: ascii(m.group())[1:-1], str(text))


def shown_lines(text: str) -> str:
    """Multi-line ``text`` (a Markdown table) for a terminal: each line through :func:`shown`."""
    return "\n".join(shown(line) for line in text.split("\n"))
