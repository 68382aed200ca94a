"""agrilogic.solver.check_docs: what every check means, read from the rules (``violation_kind/4`` and the
rule's own location and text); one comment and one documentation fact per check; templates
and categories checked when the rules load."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

from agrilogic.errors import AgrilogicError, RulesError
from agrilogic.solver.check_docs import PLACEHOLDERS, message_template
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[2]
VERIFY_DIR = ROOT / "asp" / "verify"
BROKEN = Path(__file__).resolve().parents[1] / "fixtures" / "broken"

_VIOLATION = re.compile(r"^violation\(\s*([a-z_][A-Za-z0-9_]*)\s*,")
_KIND = re.compile(r"^violation_kind\(\s*([a-z_][A-Za-z0-9_]*)\s*,\s*(\w+)\s*,\s*(\w+)\s*,", re.M)



def test_every_location_holds_its_rule(rules: RuleSet) -> None:
    checks = rules.checks()
    assert checks
    for code, info in checks.items():
        assert info.locations
        for loc, text in zip(info.locations, info.rule_texts, strict=True):
            file, line = loc.rsplit(":", 1)
            assert file.startswith("asp/verify/")
            src = (ROOT / file).read_text(encoding="utf-8").splitlines()
            assert src[int(line) - 1].replace(" ", "").startswith(f"violation({code},"), loc
            assert text.splitlines()[0] == src[int(line) - 1]
        assert info.category in {"schema", "fact", "precondition", "sequence", "feasibility"}
        assert info.severity in {"error", "warning"}
        assert info.template


def _verify_files() -> list[Path]:
    return sorted(VERIFY_DIR.glob("*.lp"))


def _undocumented(lines: list[str]) -> list[str]:
    """The ``violation(`` rules without a ``%`` comment directly above them or above their group:
    the contiguous block of the code's own rules and the helper rules written for it (never
    another code's rules or violation_kind, never across a blank line)."""
    out = []
    for i, line in enumerate(lines):
        m = _VIOLATION.match(line)
        if not m:
            continue
        code = m.group(1)
        j = i - 1
        while j >= 0:
            prev = lines[j]
            if not prev.strip() or prev.startswith("%"):
                break
            other = _VIOLATION.match(prev)
            if (other and other.group(1) != code) or prev.startswith("violation_kind("):
                break
            j -= 1
        if j < 0 or not lines[j].startswith("%"):
            out.append(f"{i + 1}: {code}")
    return out


def test_every_violation_rule_is_documented_by_a_comment() -> None:
    for path in _verify_files():
        assert _undocumented(path.read_text(encoding="utf-8").splitlines()) == [], path.name


@pytest.mark.parametrize(
    ("lines", "expected"),
    [
        (["% a", "violation(a, 0, none, none) :- x.", "violation(a, 0, none, none) :- y."], []),
        (["% a", "ok(K) :- x(K).", "violation(a, K, none, none) :- y(K), not ok(K)."], []),
        (["% a", "violation(a, 0, none, none) :-", "    x.", "violation(a, 1, none, none) :- y."], []),
        (["violation(a, 0, none, none) :- x."], ["1: a"]),
        (
            [
                "% a",
                "violation(a, 0, none, none) :- x.",
                "violation_kind(a, fact, error,",
                '    "m").',
                "violation(b, 0, none, none) :- y.",
            ],
            ["5: b"],
        ),
        (["% a", "violation(a, 0, none, none) :- x.", "violation(b, 0, none, none) :- y."], ["3: b"]),
        (["% a", "violation(a, 0, none, none) :- x.", "", "violation(a, 0, none, none) :- z."], ["4: a"]),
    ],
)
def test_comment_check_itself(lines: list[str], expected: list[str]) -> None:
    assert _undocumented(lines) == expected


def test_every_code_has_exactly_one_violation_kind() -> None:
    codes: set[str] = set()
    kinds: Counter[str] = Counter()
    for path in _verify_files():
        text = path.read_text(encoding="utf-8")
        for line in text.splitlines():
            m = _VIOLATION.match(line)
            if m:
                codes.add(m.group(1))
        for m in _KIND.finditer(text):
            kinds[m.group(1)] += 1
            assert m.group(2) in {"schema", "fact", "precondition", "sequence", "feasibility"}, m.group(0)
            assert m.group(3) in {"error", "warning"}, m.group(0)
    assert codes
    for code in codes:
        assert kinds[code] == 1, f"{code}: {kinds[code]} violation_kind facts"
    assert set(kinds) == codes  # no documentation without a check


def test_categories_are_in_their_files(rules: RuleSet) -> None:
    """One concern per file: fact.lp holds the fact checks, precondition.lp ... ."""
    for code, info in rules.checks().items():
        for loc in info.locations:
            assert Path(loc.rsplit(":", 1)[0]).stem == info.category, (code, loc)


def test_check_without_violation_kind() -> None:
    with pytest.raises(RulesError) as info:
        RuleSet.load([BROKEN / "missing_kind.lp"])
    assert info.value.location == f"{BROKEN / 'missing_kind.lp'}:2"
    assert "undocumented_check" in str(info.value)


def test_user_check_with_unknown_category_is_a_rules_error(two_leaves: Any, one_push: dict[str, Any]) -> None:
    with pytest.raises(RulesError) as info:
        Verifier(RuleSet.load([BROKEN / "bad_category.lp"])).check(two_leaves, one_push)
    assert str(BROKEN / "bad_category.lp") in str(info.value)


def test_user_template_with_unknown_placeholder(two_leaves: Any, one_push: dict[str, Any]) -> None:
    try:
        r = Verifier(RuleSet.load([BROKEN / "bad_template.lp"])).check(two_leaves, one_push)
    except AgrilogicError:
        return
    assert "template_check" in {v.code for v in r.violations}


def test_message_template_unquotes_and_checks_placeholders() -> None:
    assert message_template('"step {step}: \\"{object}\\""', "x.lp:1") == 'step {step}: "{object}"'
    assert message_template("plain", "x.lp:1") == "plain"
    with pytest.raises(RulesError) as info:
        message_template('"{nope}"', "x.lp:4")
    assert info.value.location == "x.lp:4" and "{nope}" in str(info.value)
    with pytest.raises(RulesError, match="malformed message template"):
        message_template('"{oops"', "x.lp:5")
    assert {"code", "step", "object", "detail", "class", "target"} == PLACEHOLDERS
