"""The plan (decision schema, Eq. 21): schema check, typed value, candidate atoms.

A plan is first checked against its JSON Schema (``schema`` violations); a
schema-valid plan becomes an immutable :class:`Plan` and then the candidate
atoms that the clingo verifier checks against the FACTs.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, NotRequired, TypedDict

import clingo
import fastjsonschema
import jsonschema

from agrilogic import jsonio
from agrilogic.errors import InputError, PlanFormatError
from agrilogic.ontology import Ontology
from agrilogic.schemas import plan_schema
from agrilogic.violation import Violation

SCHEMA_RULE = "agrilogic/schemas/plan.schema.json"
_IDENT = re.compile(r"[a-z][A-Za-z0-9_]*")
_SCHEMA_CODES = {
    "required": "missing_field",
    "additionalProperties": "extra_field",
    "type": "wrong_type",
    "enum": "unknown_token",
    "minItems": "wrong_length",
    "maxItems": "too_long",
    "additionalItems": "too_long",
    "exclusiveMinimum": "out_of_range",
    "minimum": "out_of_range",
    "maximum": "out_of_range",
}


class ActionJson(TypedDict):
    """One action as ``plan.schema.json`` writes it (``displacement`` [m]: a push's alpha, when given)."""

    primitive: str
    arm: str
    object_id: int
    displacement: NotRequired[float]


class PlanEvidenceJson(TypedDict):
    """The FACTs a plan claims to rely on: ``[id, attribute]`` and ``[subject, predicate, object]``."""

    attributes: list[list[int | str]]
    relations: list[list[int | str]]


class PlanJson(TypedDict):
    """A plan as ``plan.schema.json`` (:meth:`Plan.to_json`; a language model's schema-valid answer)."""

    task: str
    target_id: int | None
    cooperation: bool
    actions: list[ActionJson]
    evidence: NotRequired[PlanEvidenceJson]


@dataclass(frozen=True)
class Action:
    """One primitive a_k of Eq. (23) with its parameters theta_k."""

    primitive: str
    arm: str
    object_id: int
    displacement_m: float | None = None


@dataclass(frozen=True)
class Plan:
    """pi^(s) = (tau, v*, kappa, A) (Eq. 21) plus the FACTs it claims to rely on."""

    task: str
    target_id: int | None
    cooperation: bool
    actions: tuple[Action, ...]
    evidence_attributes: tuple[tuple[int, str], ...] = ()
    evidence_relations: tuple[tuple[int, str, int], ...] = ()

    @staticmethod
    def from_json(raw: dict[str, Any]) -> Plan:
        """Build from a SCHEMA-VALID plan (see :func:`schema_violations`)."""
        ev = raw.get("evidence") or {}
        return Plan(
            task=raw["task"],
            target_id=None if raw["target_id"] is None else int(raw["target_id"]),
            cooperation=raw["cooperation"],
            actions=tuple(
                Action(a["primitive"], a["arm"], int(a["object_id"]),
                       None if a.get("displacement") is None else float(a["displacement"]))
                for a in raw["actions"]
            ),
            evidence_attributes=tuple((int(i), str(t)) for i, t in ev.get("attributes", [])),
            evidence_relations=tuple((int(i), str(r), int(j)) for i, r, j in ev.get("relations", [])),
        )

    def to_json(self) -> PlanJson:
        actions: list[ActionJson] = []
        for a in self.actions:
            act: ActionJson = {"primitive": a.primitive, "arm": a.arm, "object_id": a.object_id}
            if a.displacement_m is not None:
                act["displacement"] = a.displacement_m
            actions.append(act)
        return {
            "task": self.task,
            "target_id": self.target_id,
            "cooperation": self.cooperation,
            "actions": actions,
            "evidence": {
                "attributes": [list(x) for x in self.evidence_attributes],
                "relations": [list(x) for x in self.evidence_relations],
            },
        }

    def candidate_atoms(self) -> tuple[clingo.Symbol, ...]:
        """The plan as candidate atoms for the verifier (see asp/verify/fact.lp)."""
        fn, num = clingo.Function, clingo.Number
        out = [fn("cand_task", [_token(self.task)]), fn("cand_coop", [num(int(self.cooperation))])]
        if self.target_id is not None:
            out.append(fn("cand_target", [num(self.target_id)]))
        for k, a in enumerate(self.actions, start=1):
            out.append(fn("cand_action", [num(k), _token(a.primitive), _token(a.arm), num(a.object_id)]))
            if a.displacement_m is not None:
                out.append(fn("cand_displacement", [num(k), num(int(round(a.displacement_m * 1000)))]))
        for i, t in self.evidence_attributes:
            out.append(fn("cand_evidence_attr", [num(i), _token(t)]))
        for i, r, j in self.evidence_relations:
            out.append(fn("cand_evidence_rel", [num(i), _token(r), num(j)]))
        return tuple(out)


_KEYWORDS = frozenset({"not"})


def _token(text: str) -> clingo.Symbol:
    """A plan token as an ASP term: a constant when it looks like one (and is no keyword), else a
    string, which clingo quotes and escapes when the atom is written out. A NUL would cut the
    string short in clingo's C API, so it is refused (schema_violations reports it first)."""
    if "\x00" in text:
        raise PlanFormatError("plan", f"token {ascii(text[:40])} contains a NUL character")
    return clingo.Function(text) if _IDENT.fullmatch(text) and text not in _KEYWORDS else clingo.String(text)


@lru_cache(maxsize=4)
def _validator(onto: Ontology) -> jsonschema.protocols.Validator:
    schema = plan_schema(onto)
    cls = jsonschema.validators.validator_for(schema)
    return cls(schema)


@lru_cache(maxsize=4)
def _fast_check(onto: Ontology) -> Callable[[object], object]:
    """A compiled validator of the same schema: a fast yes/no before the detailed pass."""
    return fastjsonschema.compile(plan_schema(onto))


def _json_path(path: Iterable[str | int]) -> str:
    out = "plan"
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else f".{part}"
    return out


_STEP = re.compile(r"^plan\.actions\[(\d+)\]")
#: Where the value checks below are defined (JSON Schema has no word for them).
VALUE_RULE = "agrilogic/jsonio.py"


def _value_violation(where: str, problem: str) -> Violation:
    m = _STEP.match(where)
    return Violation(category="schema", severity="error", code="wrong_type", message=f"{where}: {problem}",
                     rule=VALUE_RULE, step=int(m.group(1)) + 1 if m else None)


def value_violations(raw: object) -> tuple[tuple[Violation, ...], bool]:
    """What JSON Schema cannot see: NaN (it passes every range test), a string with a NUL, a
    control character or a lone surrogate, and nesting deeper than :data:`agrilogic.jsonio.MAX_DEPTH`.

    Returns:
        (violations, too_deep): too_deep means the value must not reach a recursive validator.
    """
    out: list[Violation] = []
    try:
        for where, item in jsonio.walk(raw, "plan"):
            if jsonio.non_finite(item) == "NaN":
                out.append(_value_violation(where, "NaN is not a number"))
            elif isinstance(item, str) and (problem := jsonio.bad_text(item)) is not None:
                out.append(_value_violation(where, f"string {problem}"))
    except InputError as exc:
        return (_value_violation(exc.where, exc.problem),), True
    return tuple(out), False


def schema_violations(raw: Any, onto: Ontology | None = None) -> tuple[Violation, ...]:
    """C_schema: every JSON-Schema error of the plan as a ``schema`` violation, and the
    :func:`value_violations` (NaN, control characters, depth) that JSON Schema misses."""
    onto = onto or Ontology.load()
    values, too_deep = value_violations(raw)
    if too_deep:
        return values  # the schema validators recurse: never hand them such a value
    try:
        _fast_check(onto)(raw)
        return values
    except fastjsonschema.JsonSchemaException:
        pass
    seen = {v.message.split(": ", 1)[0] for v in values}
    errors = sorted(_validator(onto).iter_errors(raw), key=lambda e: (list(map(str, e.path)), e.validator))
    out = list(values)
    for err in errors:
        where = _json_path(err.path)
        if where in seen:
            continue  # already reported as NaN / a bad string
        index = err.path[1] if len(err.path) > 1 and err.path[0] == "actions" else None
        step = index + 1 if isinstance(index, int) else None
        pointer = "/".join(str(p) for p in err.schema_path)
        out.append(
            Violation(
                category="schema", severity="error",
                code=_SCHEMA_CODES.get(str(err.validator), "schema_invalid"),
                message=f"{where}: {err.message}",
                rule=f"{SCHEMA_RULE}#/{pointer}", step=step,
            )
        )
    return tuple(out)
