"""agrilogic.solver.rules_text and RuleSet.load on hostile rules files: each is one RulesError with file:line,
never a crash of clingo's parser (non-UTF-8 bytes used to abort the process: 'PANIC: exception in
nothrow scope'), never a silently truncated program (a NUL), never code run or a file read."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import RulesError
from agrilogic.solver.rules_text import check_rules_text
from agrilogic.solver.ruleset import RuleSet

BROKEN = Path(__file__).resolve().parents[1] / "fixtures" / "broken"


@pytest.mark.parametrize(("name", "line", "says"), [
    ("not_utf8.lp", 2, "not UTF-8 text (byte 0xe9)"),
    ("nul.lp", 2, "contains a NUL character"),
    ("include.lp", 3, "#include is not allowed"),
])
def test_broken_rules_text(name: str, line: int, says: str) -> None:
    with pytest.raises(RulesError) as info:
        check_rules_text(BROKEN / name, str(BROKEN / name))
    assert info.value.location == f"{BROKEN / name}:{line}"
    assert says in str(info.value)


@pytest.mark.parametrize(("name", "line", "says"), [
    ("not_utf8.lp", 2, "not UTF-8 text"),
    ("nul.lp", 2, "NUL character"),
    ("include.lp", 3, "#include is not allowed"),
    ("script.lp", 2, "#script blocks are not allowed"),
])
def test_rule_set_load_refuses_them_with_file_and_line(name: str, line: int, says: str) -> None:
    with pytest.raises(RulesError) as info:
        RuleSet.load([BROKEN / name])
    assert info.value.location == f"{BROKEN / name}:{line}"
    assert says in info.value.one_line()


def test_include_in_a_comment_or_string_is_text_not_a_directive(tmp_path: Path) -> None:
    path = tmp_path / "fine.lp"
    path.write_text('% #include "a.lp".\n%* #include "b.lp". *%\nnote("#include \\"c.lp\\"").\n', encoding="utf-8")
    check_rules_text(path, "fine.lp")
    RuleSet.load([path])


def test_an_include_after_a_block_comment_is_found(tmp_path: Path) -> None:
    path = tmp_path / "sneaky.lp"
    path.write_text('%* a\nb *% a. #include "/etc/passwd".\n', encoding="utf-8")
    with pytest.raises(RulesError) as info:
        check_rules_text(path, "sneaky.lp")
    assert info.value.location == "sneaky.lp:2"


@pytest.mark.parametrize("char", ["\x0b", "\x0c", "\x1b", "\x7f"])
def test_control_characters_are_refused_even_where_splitlines_would_split(tmp_path: Path, char: str) -> None:
    path = tmp_path / "ctl.lp"
    path.write_text(f"a.\nb.{char}\n", encoding="utf-8")
    with pytest.raises(RulesError) as info:
        check_rules_text(path, "ctl.lp")
    assert info.value.location == "ctl.lp:2"


def test_utf8_rules_with_tabs_and_crlf_pass(tmp_path: Path) -> None:
    path = tmp_path / "ok.lp"
    path.write_bytes("% café\r\n\tok.\r\n".encode())
    check_rules_text(path, "ok.lp")


def test_an_unreadable_rules_path_is_a_rules_error(tmp_path: Path) -> None:
    with pytest.raises(RulesError, match="cannot read the rules file"):
        check_rules_text(tmp_path, "dir")


def test_a_file_name_that_is_not_utf8_is_a_rules_error(tmp_path: Path) -> None:
    path = tmp_path / "caf\udce9.lp"  # how Python spells the Latin-1 byte 0xe9 of a file name
    with pytest.raises(RulesError, match="the file name contains a lone surrogate"):
        check_rules_text(path, str(path))
