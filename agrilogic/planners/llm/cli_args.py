"""The language-model planner's parsed command-line options, for ``agrilogic plan --planner llm``.

The CLI registers the options with :func:`agrilogic.planners.llm_options.add_llm_arguments`
(light, at start-up) and calls :func:`llm_options_from_args` on the parsed namespace when the
planner runs; the result's keys are :class:`~agrilogic.planners.llm.planner.LLMOptions` fields
(``LLMOptions(**llm_options_from_args(ns))``).
"""

from __future__ import annotations

import argparse
from typing import Any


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
