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
