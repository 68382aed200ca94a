"""Command-line options of the language-model planner, for ``agrilogic plan --planner llm``.

The CLI calls :func:`add_llm_arguments` on its parser and :func:`llm_options_from_args` on the
parsed namespace; the result's keys are :class:`~agrilogic.planners.llm.planner.LLMOptions`
fields (``LLMOptions(**llm_options_from_args(ns))``).
"""

from __future__ import annotations

import argparse
from typing import Any

from agrilogic.planners.llm.backend import DEFAULT_TIMEOUT_S, MAX_RESPONSE_BYTES
from agrilogic.planners.llm.grammar import DECODINGS
from agrilogic.planners.llm.loop import DEFAULT_MAX_REPAIRS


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


def llm_options_from_args(ns: argparse.Namespace) -> dict[str, Any]:
    """The :class:`LLMOptions` keyword arguments given by a parsed namespace."""
    return {
        "model_path": ns.model,
        "url": ns.llm_url,
        "decoding": ns.decoding,
        "choices": ns.choices,
        "repair_fix": ns.repair_fix,
        "max_repairs": ns.max_repairs,
        "temperature": ns.temperature,
        "top_p": ns.top_p,
        "max_tokens": ns.max_tokens,
        "seed": ns.seed,
        "timeout_s": ns.llm_timeout,
        "log_path": ns.log,
        "verbose": bool(getattr(ns, "verbose", False)),
    }
