"""The one shape in which every check speaks: a violation record.

A violation's ``message`` and ``detail`` are bounded (:data:`MAX_TEXT_CHARS`): a check that
quotes the offending value (JSON Schema quotes it whole: ``'xxx...' is not one of [...]``)
would otherwise carry a 7 MB model answer into every record, log and repair prompt that
holds the violation. Longer text keeps its beginning and says how much was cut
(:func:`excerpt`); every check of the project writes far shorter messages.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, NotRequired, TypedDict

from agrilogic.jsonio import JsonValue, as_object

Category = Literal["schema", "fact", "precondition", "sequence", "feasibility"]
Severity = Literal["error", "warning"]
CATEGORIES: tuple[str, ...] = ("schema", "fact", "precondition", "sequence", "feasibility")
#: Longest ``message`` or ``detail`` a violation keeps [characters].
MAX_TEXT_CHARS = 2000


def excerpt(text: str, limit: int = MAX_TEXT_CHARS) -> str:
    """``text`` if it has at most ``limit`` characters, else its first ``limit`` and how many were cut."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]} ... ({len(text) - limit} more characters)"


class ViolationJson(TypedDict):
    """A violation as JSON (:meth:`Violation.to_json`; ``definitions.violation`` of the trial schema).

    :meth:`Violation.to_json` always writes ``category``, ``severity``, ``code``, ``message``,
    ``objects`` and ``rule``, then ``step`` and ``detail`` when set and the check's extras; the trial
    schema requires only ``code`` and ``message``, so a record read back may lack the others.
    ``args``: the objects again, as a trial record lists them; ``obstacle_id`` and
    ``push_candidates_tried``: the motion gate's extras (motion/screening.py ``violation``)."""

    code: str
    message: str
    category: NotRequired[str]
    severity: NotRequired[str]
    objects: NotRequired[list[int]]
    rule: NotRequired[str]
    step: NotRequired[int]
    detail: NotRequired[str]
    args: NotRequired[list[JsonValue]]
    obstacle_id: NotRequired[JsonValue]
    push_candidates_tried: NotRequired[JsonValue]


@dataclass(frozen=True)
class Violation:
    """One failed check.

    Attributes:
        category: schema | fact | precondition | sequence | feasibility.
        severity: ``error`` invalidates the plan; ``warning`` does not.
        code: stable machine-readable identifier, e.g. ``push_not_occluder``.
        message: a sentence specific enough to repair the plan (step, object, unmet FACT).
        objects: the scene object ids involved.
        rule: where the check lives, e.g. ``asp/verify/precondition.lp:42``.
        step: 1-based action index the violation is about, or None for the whole plan.
        detail: the unmet or offending FACT / token, as text, when there is one.
    """

    category: Category
    severity: Severity
    code: str
    message: str
    objects: tuple[int, ...] = ()
    rule: str = ""
    step: int | None = None
    detail: str | None = None
    extra: tuple[tuple[str, JsonValue], ...] = field(default=())

    def __post_init__(self) -> None:
        if not isinstance(self.message, str):  # rebuilt from a hand-edited record
            object.__setattr__(self, "message", str(self.message))
        if len(self.message) > MAX_TEXT_CHARS:
            object.__setattr__(self, "message", excerpt(self.message))
        if self.detail is not None:
            detail = self.detail if isinstance(self.detail, str) else _text(self.detail)
            object.__setattr__(self, "detail", excerpt(detail))
        if self.category not in CATEGORIES:
            raise ValueError(f"unknown violation category {self.category!r}")
        if self.severity not in ("error", "warning"):
            raise ValueError(f"unknown violation severity {self.severity!r}")

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    def to_json(self) -> ViolationJson:
        out: ViolationJson = {
            "category": self.category,
            "severity": self.severity,
            "code": self.code,
            "message": self.message,
            "objects": list(self.objects),
            "rule": self.rule,
        }
        if self.step is not None:
            out["step"] = self.step
        if self.detail is not None:
            out["detail"] = self.detail
        if self.extra:  # keys a check adds (the motion gate's): not known here, so written untyped
            extra = as_object(out)
            for key, value in self.extra:
                extra[key] = value
        return out


def _text(value: object) -> str:
    """A detail that is not text (a record edited by hand), as bounded text, however deep it is."""
    try:
        return excerpt(repr(value))
    except RecursionError:
        return f"<a {type(value).__name__} nested too deeply to show>"
