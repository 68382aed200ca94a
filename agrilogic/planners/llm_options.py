"""The language-model planner's command-line options and their defaults, without the planner.

``agrilogic plan`` registers these options at start-up, so this module imports only argparse:
:mod:`agrilogic.planners.llm` (its backends, grammar and repair loop) loads when the llm planner
runs. The defaults live here and the planner's modules read them from here.
:func:`agrilogic.planners.llm.cli_args.llm_options_from_args` turns the parsed options into
:class:`~agrilogic.planners.llm.planner.LLMOptions` fields.
"""

from __future__ import annotations

import argparse
import math
import urllib.parse

from agrilogic.errors import InputError
from agrilogic.threads import check_threads as check_thread_count
from agrilogic.threads import max_threads as max_threads  # re-exported: the bound of --llm-threads

#: The decoding modes of the llm planner (``--decoding``).
DECODINGS: tuple[str, ...] = ("free", "schema", "facts", "choices")
#: Per-generation (llama.cpp) / whole-request (HTTP) wall-clock limit [s].
DEFAULT_TIMEOUT_S = 120.0
#: Largest HTTP response body read [bytes]: a 512-token completion is a few kB.
MAX_RESPONSE_BYTES = 8 * 2**20
#: The paper's repair budget (Section 3.3.1): up to three repairs after the first candidate.
DEFAULT_MAX_REPAIRS = 3


def check_threads(threads: int | None, where: str = "--llm-threads") -> None:
    """``--llm-threads``: None (the default) or in [1, :func:`~agrilogic.threads.max_threads`] (ggml's
    threads spin-wait, so more threads than cores only slows everything down; 4096 drove the load
    average past 1,000). Raises :class:`InputError` otherwise."""
    check_thread_count(threads, where)


def check_sampling(temperature: float, top_p: float) -> None:
    """Raise :class:`InputError` unless ``temperature`` is a finite number >= 0 and 0 < ``top_p`` <= 1.

    NaN passes every comparison, so it is refused by name: it would be sent as ``NaN`` in a
    request body, which is not JSON.
    """
    if not isinstance(temperature, int | float) or not math.isfinite(temperature) or temperature < 0:
        raise InputError("--temperature", f"must be a finite number >= 0, got {temperature!r}")
    if not isinstance(top_p, int | float) or not math.isfinite(top_p) or not 0 < top_p <= 1:
        raise InputError("--top-p", f"must be a number in (0, 1], got {top_p!r}")


def check_url(url: str, where: str = "--llm-url") -> urllib.parse.SplitResult:
    """The parts of an OpenAI-compatible API base, or :class:`InputError` saying what is wrong with it.

    Accepted: ``http://`` or ``https://``, a host name or an IP literal (IPv6 in brackets,
    ``http://[::1]:8080/v1``), an optional port in [1, 65535]. Anything else (a port that is not
    a number or out of range, an unclosed bracket, no host) is one line, before any request.
    """
    shown = ascii(url) if len(url) <= 200 else ascii(url[:200]) + " ..."
    try:
        parts = urllib.parse.urlsplit(url)
        port = parts.port
    except ValueError as exc:
        raise InputError(where, f"{shown} is not a usable URL ({exc})") from None
    if parts.scheme not in ("http", "https"):
        raise InputError(where, f"{shown} must start with http:// or https://")
    if not parts.hostname:
        raise InputError(where, f"{shown} names no host")
    if port is not None and not 1 <= port <= 65535:
        raise InputError(where, f"{shown}: port {port} is not in [1, 65535]")
    if any(not ch.isprintable() or ch.isspace() for ch in url):
        raise InputError(where, f"{shown} contains a space or a control character")
    return parts


def add_llm_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """Add ``--model``, ``--llm-url``, ``--decoding`` ... to a parser or an argument group.

    The options go straight into ``parser`` (no nested group: argparse deprecates nesting).
    """
    group = parser
    group.add_argument("--model", metavar="PATH", default=None,
                       help="GGUF model for llama.cpp in-process (default: embedded Gemma 3 270M)")
    group.add_argument("--llm-url", metavar="URL", default=None,
                       help="OpenAI-compatible API base, e.g. http://127.0.0.1:8080/v1 "
                            "(used instead of the in-process model)")
    group.add_argument("--decoding", choices=DECODINGS, default="free",
                       help="free: generate then verify (paper); schema: grammar from the plan "
                            "schema; facts: schema grammar with ids/tokens restricted to the FACTs; "
                            "choices: the grammar admits only the solver's best valid decisions")
    group.add_argument("--choices", metavar="N", type=int, default=8,
                       help="how many solver-ranked valid decisions --decoding choices offers (8)")
    group.add_argument("--repair-fix", action="store_true",
                       help="add the nearest valid plan (explain --fix) to each repair prompt "
                            "(off by default: the paper's protocol)")
    group.add_argument("--max-repairs", metavar="N", type=int, default=DEFAULT_MAX_REPAIRS,
                       help="repair attempts after the first candidate "
                            f"(default {DEFAULT_MAX_REPAIRS})")
    group.add_argument("--temperature", type=float, default=0.2, help="sampling temperature (0.2)")
    group.add_argument("--top-p", type=float, default=0.9, help="nucleus sampling top-p (0.9)")
    group.add_argument("--max-tokens", metavar="N", type=int, default=512,
                       help="bound on generated tokens per attempt (512)")
    group.add_argument("--seed", type=int, default=0, help="sampling seed (0)")
    group.add_argument("--llm-timeout", metavar="S", type=float, default=DEFAULT_TIMEOUT_S,
                       help=f"wall-clock limit per attempt [s] ({DEFAULT_TIMEOUT_S:g}): with --llm-url a "
                            "deadline on the whole HTTP request, whose response is also capped at "
                            f"{MAX_RESPONSE_BYTES // 2**20} MiB; in-process, checked after every token. "
                            "Going past it is a failed attempt")
    group.add_argument("--log", metavar="FILE", default=None,
                       help="append each decision with all its attempts as a JSON line")
    group.add_argument("--verbose", action="store_true",
                       help="show llama.cpp's own log lines (model loading, KV cache) on stderr; "
                            "hidden by default")
