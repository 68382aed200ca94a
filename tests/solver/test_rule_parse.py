"""agrilogic.solver.rule_parse: one rule file parsed, with file:line on a syntax error; what a statement's
head is; a rule's own text."""

from __future__ import annotations

from pathlib import Path

import pytest
from clingo import ast

from agrilogic.errors import RulesError
from agrilogic.solver.rule_parse import head_name, parse_rule_file, source_lines
from agrilogic.solver.ruleset import RuleSet

BROKEN = Path(__file__).resolve().parents[1] / "fixtures" / "broken"


def test_syntax_error_reports_file_and_line() -> None:
    with pytest.raises(RulesError) as info:
        RuleSet.load([BROKEN / "syntax_error.lp"])
    assert info.value.location == f"{BROKEN / 'syntax_error.lp'}:3"
    assert str(info.value).startswith(f"{BROKEN / 'syntax_error.lp'}:3: ")
    assert "syntax error" in str(info.value)
    assert "\n" not in info.value.one_line()


def test_parse_head_and_source(tmp_path: Path) -> None:
    path = tmp_path / "r.lp"
    path.write_text("% a comment\nok(X) :-\n    x(X).\n:- bad.\nfact(1).\n", encoding="utf-8")
    stmts = parse_rule_file(path, "r.lp")
    heads = [head_name(s) for s in stmts]
    rule = next(s for s, h in zip(stmts, heads, strict=True) if h is not None and h[0] == "ok")
    assert [h[0] for h in heads if h is not None] == ["ok", "fact"]  # not the comment, #program or :- bad
    assert stmts[-1].ast_type == ast.ASTType.Rule and heads.count(None) == len(stmts) - 2
    assert source_lines(path, rule.location.begin.line, rule.location.end.line) == "ok(X) :-\n    x(X)."
    assert stmts[0].ast_type == ast.ASTType.Program


def test_script_blocks_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "s.lp"
    path.write_text("a.\n#script (python)\ndef f(): pass\n#end.\n", encoding="utf-8")
    with pytest.raises(RulesError) as info:
        parse_rule_file(path, "s.lp")
    assert info.value.location == "s.lp:2" and "#script" in str(info.value)


def test_program_parts_outside_the_allowed_ones_are_refused(tmp_path: Path) -> None:
    from agrilogic.solver.rule_parse import BASE_ONLY, program_parts

    path = tmp_path / "p.lp"
    path.write_text("a.\n#program base.\nb.\n#program step(t).\nc(t).\n", encoding="utf-8")
    stmts = parse_rule_file(path, "p.lp")  # None: any part (the packaged files)
    assert program_parts(stmts) == {("base", 0), ("step", 1)}
    assert parse_rule_file(path, "p.lp", {("base", 0), ("step", 1)}) == stmts
    with pytest.raises(RulesError) as info:
        parse_rule_file(path, "p.lp", BASE_ONLY)
    assert info.value.location == "p.lp:4"
    assert str(info.value).startswith("p.lp:4: #program step(t). is refused: only the parts base/0 are grounded")
    base = tmp_path / "base.lp"
    base.write_text("#program base.\na.\n", encoding="utf-8")
    assert program_parts(parse_rule_file(base, "base.lp", BASE_ONLY)) == BASE_ONLY
