"""What every check of the rules means, read from the rules themselves.

Each violation code has one ``violation_kind(Code, Category, Severity, "template")`` fact (its
documentation) and one or more ``violation(Code, ...)`` rules (where it is decided). A
:class:`CheckInfo` joins the two, with the ``file:line`` and text of every rule, so ``agrilogic
rules``, the verifier's messages and ``explain`` all quote the same source. The message
templates may only use the :data:`PLACEHOLDERS` the verifier fills in.
"""

from __future__ import annotations

import string
from collections.abc import Iterable
from dataclasses import dataclass

from agrilogic.errors import RulesError
from agrilogic.solver.rule_parse import RuleFile, head_name, source_lines
from agrilogic.violation import CATEGORIES

#: The placeholders a violation_kind message template may use.
PLACEHOLDERS = frozenset({"code", "step", "object", "detail", "class", "target"})


@dataclass(frozen=True)
class CheckInfo:
    """What a violation code means, from its ``violation_kind/4`` fact and its rule."""

    code: str
    category: str
    severity: str
    template: str
    locations: tuple[str, ...]  # "asp/verify/precondition.lp:42", one per rule
    rule_texts: tuple[str, ...]


def collect_checks(files: Iterable[RuleFile]) -> dict[str, CheckInfo]:
    """Every violation code decided in ``files``, with its documentation and rule locations.

    Raises:
        RulesError: a code without a ``violation_kind/4`` fact, an unknown category, a severity
            other than error/warning, or a malformed template; with the rule's ``file:line``.
    """
    kinds: dict[str, tuple[str, str, str, str]] = {}
    locs: dict[str, list[tuple[str, str]]] = {}
    for f in files:
        for stmt in f.statements:
            head = head_name(stmt)
            if head is None:
                continue
            name, args = head
            if name == "violation_kind" and len(args) == 4 and not stmt.body:
                code, cat, sev, tmpl = (str(a) for a in args)
                where = f"{f.display}:{stmt.location.begin.line}"
                kinds[code] = (cat, sev, message_template(tmpl, where), where)
            elif name == "violation" and len(args) == 4:
                loc = stmt.location
                text = source_lines(f.path, loc.begin.line, loc.end.line)
                locs.setdefault(str(args[0]), []).append((f"{f.display}:{loc.begin.line}", text))
    out: dict[str, CheckInfo] = {}
    for code, found in locs.items():
        if code not in kinds:
            raise RulesError(f"violation code {code} has no violation_kind/4 fact", found[0][0])
        cat, sev, tmpl, where = kinds[code]
        if cat not in CATEGORIES:
            raise RulesError(f"violation_kind of {code}: unknown category {cat!r} (expected one of: "
                             f"{', '.join(CATEGORIES)})", where)
        if sev not in ("error", "warning"):
            raise RulesError(f"violation_kind of {code}: severity must be error or warning, got {sev!r}", where)
        out[code] = CheckInfo(code, cat, sev, tmpl, tuple(x for x, _ in found), tuple(t for _, t in found))
    return out


def message_template(raw: str, where: str) -> str:
    """Unquote a message template and check its {placeholders}."""
    text = raw[1:-1].replace('\\"', '"') if raw.startswith('"') else raw
    try:
        names = {name for _, name, _, _ in string.Formatter().parse(text) if name is not None}
    except ValueError as exc:
        raise RulesError(f"malformed message template ({exc})", where) from None
    unknown = sorted(names - PLACEHOLDERS)
    if unknown:
        raise RulesError(f"message template uses unknown placeholder {{{unknown[0]}}} "
                         f"(allowed: {', '.join(sorted(PLACEHOLDERS))})", where)
    return text
