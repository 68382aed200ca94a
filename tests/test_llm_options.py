"""agrilogic.planners.llm_options: the llm planner's options, registered without the planner;
the planner's modules read their defaults from here."""

from __future__ import annotations

import argparse

from agrilogic.planners.llm import backend, grammar, loop, planner
from agrilogic.planners.llm_options import (
    DECODINGS,
    DEFAULT_MAX_REPAIRS,
    DEFAULT_TIMEOUT_S,
    MAX_RESPONSE_BYTES,
    add_llm_arguments,
)


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_llm_arguments(parser.add_argument_group("llm planner"))
    return parser.parse_args(list(argv))


def test_the_defaults_are_the_constants() -> None:
    args = _parse()
    assert (args.decoding, args.max_repairs, args.llm_timeout) == ("free", DEFAULT_MAX_REPAIRS, DEFAULT_TIMEOUT_S)
    assert (args.temperature, args.top_p, args.max_tokens, args.choices, args.seed) == (0.2, 0.9, 512, 8, 0)


def test_the_planner_uses_the_same_values() -> None:
    assert planner.LLMOptions.max_repairs == DEFAULT_MAX_REPAIRS
    assert planner.LLMOptions.timeout_s == DEFAULT_TIMEOUT_S
    assert grammar.DECODINGS is DECODINGS and loop.DEFAULT_MAX_REPAIRS is DEFAULT_MAX_REPAIRS
    assert not hasattr(backend, "DEFAULT_TIMEOUT_S")  # one definition, here
    assert MAX_RESPONSE_BYTES == 8 * 2**20


def test_help_states_the_defaults() -> None:
    parser = argparse.ArgumentParser()
    add_llm_arguments(parser.add_argument_group("llm planner"))
    text = " ".join(a.help or "" for a in parser._actions)
    assert f"(default {DEFAULT_MAX_REPAIRS})" in text and "[s] (120)" in text and "8 MiB" in text
    for mode in DECODINGS:
        assert mode in text
