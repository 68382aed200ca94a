"""The one shape in which every check speaks: a violation record."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

Category = Literal["schema", "fact", "precondition", "sequence", "feasibility"]
Severity = Literal["error", "warning"]
CATEGORIES: tuple[str, ...] = ("schema", "fact", "precondition", "sequence", "feasibility")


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
    extra: tuple[tuple[str, Any], ...] = field(default=())

    def __post_init__(self) -> None:
        if self.category not in CATEGORIES:
            raise ValueError(f"unknown violation category {self.category!r}")
        if self.severity not in ("error", "warning"):
            raise ValueError(f"unknown violation severity {self.severity!r}")

    @property
    def is_error(self) -> bool:
        return self.severity == "error"

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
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
        for key, value in self.extra:
            out[key] = value
        return out
