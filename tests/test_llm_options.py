"""agrilogic.planners.llm_options: the llm planner's options, registered without the planner;
the planner's modules read their defaults from here."""

from __future__ import annotations

import argparse
import math
import os

import pytest

from agrilogic.errors import InputError
from agrilogic.planners.llm import backend, grammar, loop, planner
from agrilogic.planners.llm_options import (
    DECODINGS,
    DEFAULT_MAX_REPAIRS,
    DEFAULT_TIMEOUT_S,
    MAX_RESPONSE_BYTES,
    add_llm_arguments,
    check_sampling,
    check_threads,
    check_url,
    max_threads,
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


# ---------------------------------------------------------------------------------------------
# Bounds checked before anything runs (issue 31, items 8 and 10): one line, exit 2
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("temperature", [math.nan, math.inf, -math.inf, -0.1])
def test_a_temperature_that_is_not_a_finite_number_ge_0_is_refused(temperature: float) -> None:
    with pytest.raises(InputError, match="--temperature: must be a finite number >= 0"):
        check_sampling(temperature, 0.9)


@pytest.mark.parametrize("top_p", [math.nan, math.inf, 0.0, 1.5, -1.0])
def test_a_top_p_outside_0_1_is_refused(top_p: float) -> None:
    with pytest.raises(InputError, match="--top-p"):
        check_sampling(0.2, top_p)


def test_sampling_in_bounds_passes() -> None:
    check_sampling(0.0, 1.0)
    check_sampling(0.2, 0.9)


def test_threads_are_bounded_by_the_machine() -> None:
    bound = max_threads()
    assert 1 <= bound <= (os.cpu_count() or 1)
    check_threads(None)
    check_threads(1)
    check_threads(bound)
    for bad in (0, -1, bound + 1, 4096):
        with pytest.raises(InputError, match=rf"--llm-threads: must be an integer in \[1, {bound}\] \(the CPUs"):
            check_threads(bad)


@pytest.mark.parametrize(("url", "problem"), [
    ("http://127.0.0.1:99999/v1", "Port out of range"),
    ("http://127.0.0.1:abc/v1", "is not a usable URL"),
    ("http://127.0.0.1:0/v1", "port 0 is not in [1, 65535]"),
    ("http://[::1/v1", "is not a usable URL"),
    ("http://[not-an-ip]:8080/v1", "is not a usable URL"),
    ("http://::1:8080/v1", "is not a usable URL"),
    ("ftp://127.0.0.1/v1", "must start with http:// or https://"),
    ("127.0.0.1:8080/v1", "must start with http:// or https://"),
    ("http:///v1", "names no host"),
    ("http://127.0.0.1:8080/v1\x1b[2J", "control character"),
])
def test_an_unusable_url_is_one_line(url: str, problem: str) -> None:
    with pytest.raises(InputError) as err:
        check_url(url)
    line = err.value.one_line()
    assert line.startswith("--llm-url: ") and problem in line and "\x1b" not in line


@pytest.mark.parametrize("url", ["http://127.0.0.1:8080/v1", "https://example.org/v1", "http://[::1]:8080/v1",
                                 "http://[fe80::1]/v1", "http://localhost/v1"])
def test_a_usable_url_passes(url: str) -> None:
    assert check_url(url).hostname
