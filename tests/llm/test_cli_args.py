"""The --planner llm command-line options."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.errors import InputError
from agrilogic.planners.llm.cli_args import llm_options_from_args
from agrilogic.planners.llm.planner import LLMOptions
from agrilogic.planners.llm_options import add_llm_arguments


def parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_llm_arguments(parser.add_argument_group("llm planner"))
    return parser.parse_args(list(argv))


def test_defaults_are_the_paper_configuration() -> None:
    options = LLMOptions(**llm_options_from_args(parse()))
    assert (options.temperature, options.top_p, options.max_tokens) == (0.2, 0.9, 512)
    assert options.max_repairs == 3 and options.decoding == "free" and options.seed == 0
    assert options.model_path is None and options.url is None and options.log_path is None
    assert options.verbose is False  # llama.cpp's own log lines hidden


def test_every_option() -> None:
    ns = parse("--model", "m.gguf", "--llm-url", "http://127.0.0.1:8080/v1", "--decoding",
               "facts", "--max-repairs", "1", "--temperature", "0", "--top-p", "0.5",
               "--max-tokens", "64", "--seed", "7", "--log", "out.jsonl", "--choices", "5",
               "--repair-fix", "--llm-timeout", "5", "--verbose")
    assert llm_options_from_args(ns) == {
        "model_path": "m.gguf", "url": "http://127.0.0.1:8080/v1", "decoding": "facts",
        "choices": 5, "repair_fix": True,
        "max_repairs": 1, "temperature": 0.0, "top_p": 0.5, "max_tokens": 64, "seed": 7,
        "timeout_s": 5.0, "log_path": "out.jsonl", "verbose": True,
    }


def test_bad_decoding_is_rejected_by_argparse() -> None:
    with pytest.raises(SystemExit):
        parse("--decoding", "json")


@pytest.mark.parametrize("fields", [
    {"max_repairs": -1}, {"max_tokens": 0}, {"top_p": 0.0}, {"temperature": -0.1},
    {"decoding": "json"}, {"timeout_s": 0.0}, {"timeout_s": float("nan")},
])
def test_bad_values_are_input_errors(fields: dict[str, object]) -> None:
    with pytest.raises(InputError):
        LLMOptions(**fields)  # type: ignore[arg-type]


FIG4 = Path(__file__).resolve().parents[2] / "examples" / "fig4_leaf_occlusion.json"


def _one_line_exit_2(res: SimpleNamespace, *needles: str) -> None:
    assert res.rc == 2, (res.rc, res.out, res.err)
    assert res.err.count("\n") == 1 and res.err.startswith("agrilogic: error: "), res.err
    assert "Traceback" not in res.err and "\x1b" not in res.err
    for needle in needles:
        assert needle in res.err, res.err


@pytest.mark.parametrize(("option", "needle"), [
    (["--temperature", "nan"], "--temperature: must be a finite number >= 0, got nan"),
    (["--temperature", "inf"], "--temperature: must be a finite number >= 0, got inf"),
    (["--temperature", "-1"], "--temperature"),
    (["--top-p", "nan"], "--top-p"),
    (["--llm-url", "http://127.0.0.1:99999/v1"], "Port out of range"),
    (["--llm-url", "http://127.0.0.1:port/v1"], "is not a usable URL"),
    (["--llm-url", "http://[::1/v1"], "is not a usable URL"),
])
def test_plan_refuses_unusable_llm_options_in_one_line(cli: Callable[..., SimpleNamespace], option: list[str],
                                                       needle: str) -> None:
    url = [] if "--llm-url" in option else ["--llm-url", "http://127.0.0.1:9/v1"]
    _one_line_exit_2(cli("plan", FIG4, "--planner", "llm", *url, *option), needle)


@pytest.mark.parametrize(("option", "needle"), [
    (["--llm-threads", "4096"], "--llm-threads: must be an integer in [1, "),
    (["--llm-threads", "0"], "--llm-threads"),
    (["--temperature", "nan"], "--temperature"),
    (["--llm-url", "http://[::1/v1"], "--llm-url"),
])
def test_campaign_refuses_unusable_llm_options_before_any_trial(
        cli: Callable[..., SimpleNamespace], tmp_path: Path, option: list[str], needle: str) -> None:
    res = cli("campaign", "--planner", "llm", "--trials", "1", "--out", tmp_path / "run", "--no-progress", *option)
    _one_line_exit_2(res, needle)
    assert not (tmp_path / "run" / "trials.jsonl").exists()
