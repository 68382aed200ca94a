"""The one strict reader of a log line: every hand-edited line is one InputError with its place."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.lines import parse_record, read_records

LOG = Path(__file__).resolve().parents[1] / "fixtures" / "run" / "trials.jsonl"


def record() -> dict[str, Any]:
    raw: dict[str, Any] = json.loads(LOG.read_text(encoding="utf-8").splitlines()[0])
    return raw


def test_a_record_line_parses() -> None:
    assert parse_record(json.dumps(record()), "x:1")["trial_id"] == "t1"


@pytest.mark.parametrize(("line", "problem"), [
    ("[]", "a JSON list, not an object"),
    ('"hello"', "a JSON str, not an object"),
    ("17", "a JSON int, not an object"),
    ("null", "a JSON NoneType, not an object"),
    ("[" * 10_000 + "]" * 10_000, "nested deeper than 32 levels"),
    ('{"a": NaN}', "NaN is not a JSON number"),
    ('{"a": -Infinity}', "-Infinity is not a JSON number"),
    ('{"a": ' + "9" * 5000 + "}", "more than 4,300 digits"),
    ("{not json", "not JSON"),
])
def test_hand_edited_lines_are_one_line_errors(line: str, problem: str) -> None:
    with pytest.raises(InputError, match="^x:7: ") as err:
        parse_record(line, "x:7")
    assert problem in err.value.problem


def test_a_string_config_is_not_a_record() -> None:
    raw = record()
    raw["config"] = "rules"
    with pytest.raises(InputError, match="not a trial record"):
        parse_record(json.dumps(raw), "x:1")


def test_bytes_that_are_not_utf8() -> None:
    with pytest.raises(InputError, match="not UTF-8"):
        parse_record(b'{"a": "\xff"}', "x:1")


def test_a_record_holding_a_line_separator_stays_one_line(tmp_path: Path) -> None:
    raw = record()
    raw["attempts"][0]["raw"] = "a\u2028b\u0085c\x1cd"  # splitlines() would cut the line at each
    path = tmp_path / "trials.jsonl"
    path.write_text(json.dumps(raw, ensure_ascii=False) + "\n", encoding="utf-8")
    ((n, back),) = read_records(path)
    assert n == 1 and back["attempts"][0]["raw"] == "a\u2028b\u0085c\x1cd"


def test_a_lone_surrogate_is_refused_and_a_surrogate_pair_is_not() -> None:
    raw = record()
    raw["config"]["label"] = "\ud800"
    with pytest.raises(InputError, match=r"^x:2: not a trial record \(config.label holds a lone surrogate"):
        parse_record(json.dumps(raw), "x:2")
    raw["config"]["label"] = "rules \U0001f600"  # written as the pair \ud83d\ude00: one character, kept
    assert parse_record(json.dumps(raw), "x:2")["config"]["label"] == "rules \U0001f600"
