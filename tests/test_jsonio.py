"""agrilogic.jsonio: the depth, digit and character bounds on every JSON input, at their edges."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic import jsonio
from agrilogic.errors import InputError


def nested(levels: int) -> str:
    return "[" * levels + "]" * levels


@pytest.mark.parametrize("levels", [0, 1, 5, jsonio.MAX_DEPTH])
def test_text_depth_counts_arrays_and_objects(levels: int) -> None:
    assert jsonio.text_depth(nested(levels)) == levels
    assert jsonio.text_depth('{"a": ' + nested(levels) + "}") == levels + 1


def test_text_depth_skips_brackets_inside_strings() -> None:
    assert jsonio.text_depth('["[[[[", "\\"[[[", {"k": "}}}]]]"}]') == 2


def test_text_depth_stops_counting_past_the_limit() -> None:
    assert jsonio.text_depth(nested(10_000), limit=3) == 4


def test_the_deepest_allowed_document_loads_and_one_more_level_does_not() -> None:
    assert jsonio.loads(nested(jsonio.MAX_DEPTH), "x") == json.loads(nested(jsonio.MAX_DEPTH))
    with pytest.raises(InputError, match=f"nested deeper than {jsonio.MAX_DEPTH} levels"):
        jsonio.loads(nested(jsonio.MAX_DEPTH + 1), "x")


def test_ten_thousand_levels_is_one_input_error() -> None:
    with pytest.raises(InputError) as info:
        jsonio.loads('{"a": ' + nested(10_000) + "}", "deep.json")
    assert info.value.one_line().startswith("deep.json: JSON nested deeper than")


def test_an_integer_over_4300_digits_is_an_input_error_and_4300_digits_load() -> None:
    assert jsonio.loads("9" * 4300, "x") == int("9" * 4300)
    with pytest.raises(InputError, match="more than 4,300 digits"):
        jsonio.loads('{"id": ' + "9" * 5000 + "}", "x")


def test_malformed_json_names_line_and_column() -> None:
    with pytest.raises(InputError) as info:
        jsonio.loads('{\n  "a": 1\n  "b": 2}', "f.json")
    assert info.value.where == "f.json:3:3"
    assert "malformed JSON" in info.value.problem


def test_bytes_must_be_utf8() -> None:
    assert jsonio.loads('{"k": "ü"}'.encode(), "x") == {"k": "ü"}
    with pytest.raises(InputError, match="not UTF-8 text .byte 0xff at offset 2"):
        jsonio.loads(b'["\xff"]', "x")


def test_nan_and_infinity_are_parsed_for_the_readers_to_judge() -> None:
    value = jsonio.loads("[NaN, Infinity, -Infinity, 1.5]", "x")
    assert [jsonio.non_finite(v) for v in value] == ["NaN", "Infinity", "-Infinity", None]
    assert jsonio.non_finite(10**400) is None  # an int is finite, however long


def test_read_names_the_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="scene not found"):
        jsonio.read(tmp_path / "missing.json", "scene")
    with pytest.raises(InputError, match="cannot read scene"):
        jsonio.read(tmp_path, "scene")
    (tmp_path / "ok.json").write_text('{"a": [1]}', encoding="utf-8")
    assert jsonio.read(tmp_path / "ok.json") == {"a": [1]}


@pytest.mark.parametrize(("text", "says"), [
    ("a\x00b", "a NUL character (U+0000) at position 1"),
    ("bell\x07", "a control character (U+0007) at position 4"),
    ("\x1b[31m", "a control character (U+001B)"),
    ("del\x7f", "a control character (U+007F)"),
    ("c1\x85", "a control character (U+0085)"),
    ("\ud800", "a lone surrogate (U+D800)"),
])
def test_bad_text(text: str, says: str) -> None:
    problem = jsonio.bad_text(text)
    assert problem is not None and says in problem


@pytest.mark.parametrize("text", ["", "plain", "tab\tnew\nline\r", "ü ß 漢字 🍅", "#include \"x\" %*"])
def test_good_text(text: str) -> None:
    assert jsonio.bad_text(text) is None


def test_walk_visits_keys_and_values_with_their_paths() -> None:
    seen = dict(jsonio.walk({"a": [1, {"b c": None}]}, "v"))
    assert seen["v.a"] == [1, {"b c": None}]
    assert seen["v.a[0]"] == 1
    assert seen["v.a[1]['b c'] (key)"] == "b c"
    assert "v.a (key)" in seen


def test_walk_and_check_value_bound_the_depth_without_recursing() -> None:
    deep: list[object] = []
    for _ in range(10_000):
        deep = [deep]
    with pytest.raises(InputError, match="nested deeper"):
        jsonio.check_value(deep, "v")
    ok: list[object] = []
    for _ in range(jsonio.MAX_DEPTH - 1):
        ok = [ok]
    jsonio.check_value(ok, "v")


def test_check_value_names_the_offending_string_and_escapes_keys() -> None:
    with pytest.raises(InputError) as info:
        jsonio.check_value({"objects": [{"note": "x\x00"}]}, "s.json: scene")
    assert info.value.where == "s.json: scene.objects[0].note"
    with pytest.raises(InputError) as info:
        jsonio.check_value({"k\n\x01": 1}, "s")
    assert "\n" not in info.value.one_line() and "\\x01" in info.value.where


def _walk_refuses(value: object, max_depth: int) -> bool:
    """The slow oracle: every item through :func:`jsonio.walk` and :func:`jsonio.bad_text`."""
    try:
        return any(isinstance(item, str) and jsonio.bad_text(item) is not None
                   for _, item in jsonio.walk(value, "v", max_depth))
    except InputError:
        return True


def test_check_value_fast_path_refuses_exactly_what_the_walk_refuses() -> None:
    import random
    rng = random.Random(7)
    leaves: list[object] = [1, 2.5, None, True, "ok", "", "x\x00", "\ud800", "tab\tok", "\x1b[0m", "é"]

    def value(depth: int) -> object:
        roll = rng.random()
        if depth > 5 or roll < 0.4:
            return rng.choice(leaves)
        if roll < 0.7:
            return [value(depth + 1) for _ in range(rng.randrange(4))]
        return {rng.choice(["a", "b c", "k\x01", "\x7f", "z"]): value(depth + 1) for _ in range(rng.randrange(4))}

    refused = 0
    for _ in range(2000):
        v, depth = value(0), rng.choice([3, 4, jsonio.MAX_DEPTH])
        expected = _walk_refuses(v, depth)
        refused += expected
        if expected:
            with pytest.raises(InputError):
                jsonio.check_value(v, "v", depth)
        else:
            jsonio.check_value(v, "v", depth)
    assert 200 < refused < 1800  # both outcomes are exercised


# ---------------------------------------------------------------------------------------------
# Issue 31, items 9 and 10: the size of one input is bounded before it is all read
# ---------------------------------------------------------------------------------------------
class _Counting(io.BytesIO):
    """An endless stream of spaces that counts what was read from it."""

    def __init__(self) -> None:
        super().__init__()
        self.read_bytes = 0

    def read(self, size: int | None = -1) -> bytes:
        assert size is not None and 0 < size <= 2**20, size  # never "all of it"
        self.read_bytes += size
        return b" " * size


def test_read_capped_stops_one_byte_past_the_cap() -> None:
    stream = _Counting()
    with pytest.raises(InputError, match="more than 1 MiB .the bound on one input; stopped reading"):
        jsonio.read_capped(stream, "<stdin>", cap_bytes=2**20)
    assert stream.read_bytes == 2**20 + 1
    assert jsonio.read_capped(io.BytesIO(b"x" * 2**20), "f", cap_bytes=2**20) == b"x" * 2**20


def test_reading_dev_zero_is_refused_at_the_cap() -> None:
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    with pytest.raises(InputError, match="/dev/zero: more than 64 MiB"):
        jsonio.read("/dev/zero", "scene")


def test_a_file_over_the_cap_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(jsonio, "MAX_INPUT_BYTES", 1000)
    big = tmp_path / "big.json"
    big.write_text("[" + " " * 2000 + "]")
    with pytest.raises(InputError, match="big.json: more than"):
        jsonio.read(big)
    ok = tmp_path / "ok.json"
    ok.write_text("[" + " " * 900 + "]")
    assert jsonio.read(ok) == []


def test_a_path_component_over_255_bytes_is_one_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read scene .File name too long") as err:
        jsonio.read(tmp_path / ("a" * 300 + ".json"), "scene")
    assert len(err.value.one_line()) < 400


def test_the_command_line_caps_stdin_and_files(cli: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    fig4 = Path(__file__).resolve().parents[1] / "examples" / "fig4_leaf_occlusion.json"
    monkeypatch.setattr(jsonio, "MAX_INPUT_BYTES", 2**20)
    res = cli("check", fig4, "-", stdin="[" + " " * (2**20 + 10) + "]")
    assert res.rc == 2 and res.err == "agrilogic: error: <stdin>: more than 1 MiB (the bound on one input)\n"
    if Path("/dev/zero").exists():
        res = cli("facts", "/dev/zero")
        assert res.rc == 2 and res.err.startswith("agrilogic: error: /dev/zero: more than 1 MiB")


def test_as_object_is_the_typed_block_itself() -> None:
    from agrilogic.plan import Plan

    block = Plan("idle", None, False, ()).to_json()
    widened = jsonio.as_object(block)
    assert widened is block and json.loads(json.dumps(widened)) == block  # no copy, nothing changed
