"""One bad model output is one failed attempt: NaN, Infinity, huge or out-of-range ids, deep JSON,
a trickling or mid-body-closing server, through the real loopback server, in-process and on the
command line. Never an internal error, and the result is always strict JSON."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner

FIG4 = Path(__file__).resolve().parents[2] / "examples" / "fig4_leaf_occlusion.json"


@pytest.mark.parametrize(("name", "problem"), [
    ("nan_target.txt", "NaN is not a JSON number"),
    ("infinite_displacement.txt", "Infinity is not a JSON number"),
    ("overflow_float.txt", "out of range"),
    ("huge_id.txt", "more than 4300 digits"),
    ("deep.txt", "nested deeper than 32 levels"),
])
def test_unusable_json_is_a_failed_attempt(hostile: str, fig4_facts: Any, name: str, problem: str) -> None:
    planner = LLMPlanner(LLMOptions(url=f"{hostile}/content/{name}/v1", max_repairs=1, timeout_s=10))
    out = planner.plan(fig4_facts).to_json()
    assert out["plan"] is None and len(out["attempts"]) == 2
    assert all(problem in a["parse_error"] for a in out["attempts"])
    assert problem in out["failure"]["reason"]
    json.dumps(out, allow_nan=False)  # what is recorded is strict JSON


def test_out_of_range_ids_are_schema_violations_and_repaired(hostile: str, fig4_facts: Any) -> None:
    planner = LLMPlanner(LLMOptions(url=f"{hostile}/content/big_id.txt/v1", max_repairs=1, timeout_s=10))
    out = planner.plan(fig4_facts).to_json()
    assert out["plan"] is None and len(out["attempts"]) == 2
    codes = {v["code"] for v in out["attempts"][0]["violations"]}
    assert "out_of_range" in codes
    assert "out_of_range" in out["attempts"][1]["prompt"] or "range" in out["attempts"][1]["prompt"]
    json.dumps(out, allow_nan=False)


@pytest.mark.parametrize(("mode", "problem"), [
    ("trickle", "no complete answer within 0.5 s"),
    ("midbody", "closed the connection mid-response"),
    ("huge", "byte cap"),
    ("envelope/deep.txt", "nested deeper"),
    ("content/nan_target.txt", "NaN is not a JSON number"),
    ("content/deep.txt", "nested deeper"),
    ("content/huge_id.txt", "more than 4300 digits"),
])
def test_plan_on_the_command_line_ends_in_a_clean_planning_failure(
        hostile: str, cli: Callable[..., SimpleNamespace], mode: str, problem: str) -> None:
    start = time.perf_counter()
    res = cli("plan", FIG4, "--planner", "llm", "--llm-url", f"{hostile}/{mode}/v1", "--max-repairs", "1",
              "--llm-timeout", "0.5", "--json")
    assert res.rc == 1, res.err
    assert "internal error" not in res.err and "Traceback" not in res.err
    out = json.loads(res.out, parse_constant=lambda c: pytest.fail(f"non-JSON {c} in the output"))
    assert out["plan"] is None and problem in out["failure"]["reason"]
    assert time.perf_counter() - start < 10  # two attempts, each under its 0.5 s deadline


def test_llm_timeout_is_a_plan_option(cli: Callable[..., SimpleNamespace]) -> None:
    res = cli("plan", "--help")
    assert "--llm-timeout" in res.out and "whole HTTP request" in " ".join(res.out.split())
    bad = cli("plan", FIG4, "--planner", "llm", "--llm-url", "http://127.0.0.1:9/v1", "--llm-timeout", "0")
    assert bad.rc == 2 and "--llm-timeout" in bad.err and "\n" not in bad.err.strip()


# ---------------------------------------------------------------------------------------------
# Issue 31, item 6: a large answer is stored once per attempt, and its echo is bounded
# ---------------------------------------------------------------------------------------------
def test_a_large_answer_is_stored_once_per_attempt(hostile: str, cli: Callable[..., SimpleNamespace],
                                                   tmp_path: Path) -> None:
    from agrilogic.planners.llm.loop import MAX_PROBLEM_CHARS, MAX_PROBLEMS, MAX_QUOTED_CHARS

    size = 2_000_000
    log = tmp_path / "log.jsonl"
    res = cli("plan", FIG4, "--planner", "llm", "--llm-url", f"{hostile}/big/{size}/v1", "--max-repairs", "3",
              "--json", "--log", log)
    assert res.rc == 1, res.err
    out = json.loads(res.out)
    attempts = out["attempts"]
    assert len(attempts) == 4 and all(len(a["raw"]) > size for a in attempts)
    raw_total = sum(len(a["raw"]) for a in attempts)
    # the raw answer once per attempt, and little else (was 22 times the answer: ~5 copies per attempt)
    assert len(res.out) < raw_total + 200_000, len(res.out) / raw_total
    assert log.stat().st_size < raw_total + 200_000
    for a in attempts:
        assert a["plan"] is None and "not repeated" in a["plan_omitted"]
        assert all(len(v["message"]) < 2100 for v in a["violations"])
        assert len(a["prompt"]) < 8_000 + MAX_QUOTED_CHARS + MAX_PROBLEMS * (MAX_PROBLEM_CHARS + 40)
    assert len(out["failure"]["reason"]) < MAX_PROBLEMS * (MAX_PROBLEM_CHARS + 40)
    assert "more characters" in attempts[1]["prompt"]  # the echo says it was cut


def test_a_normal_answer_is_stored_and_echoed_as_before(hostile: str, fig4_facts: Any) -> None:
    """Below the bounds nothing changes: the parsed plan is stored, the repair prompt quotes all of it."""
    planner = LLMPlanner(LLMOptions(url=f"{hostile}/big/40/v1", max_repairs=1, timeout_s=10))
    out = planner.plan(fig4_facts).to_json()
    first, second = out["attempts"]
    assert first["plan"] == json.loads(first["raw"]) and "plan_omitted" not in first
    assert " ".join(first["raw"].split()) in second["prompt"]
    errors = [v for v in first["violations"] if v["severity"] == "error"]
    assert errors
    for v in errors:
        assert f"- [{v['category']}/{v['code']}] {v['message']}\n" in second["prompt"]


# ---------------------------------------------------------------------------------------------
# Issue 31, item 11: ESC, BEL and other control bytes from a server never reach the terminal raw
# ---------------------------------------------------------------------------------------------
def test_control_bytes_from_the_server_are_escaped(hostile: str, cli: Callable[..., SimpleNamespace]) -> None:
    res = cli("plan", FIG4, "--planner", "llm", "--llm-url", f"{hostile}/status/v1", "--max-repairs", "0")
    assert res.rc == 1, res.err
    shown = res.out + res.err
    assert "HTTP 503" in shown and "\\x1b[2J" in shown and "\\x07" in shown
    assert not any(ch in shown for ch in "\x1b\x07\x9b"), ascii(shown)
    as_json = cli("plan", FIG4, "--planner", "llm", "--llm-url", f"{hostile}/status/v1", "--max-repairs", "0",
                  "--json")
    assert "\x1b" not in as_json.out and "\x07" not in as_json.out
