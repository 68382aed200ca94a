"""The editable prompt template (``agrilogic/prompts/plan.txt``) and its rendering.

The file has two sections, ``[plan]`` and ``[repair]`` (each header alone on a line); lines
starting with ``#`` are comments.  Both are :class:`string.Template` texts.  ``[plan]`` receives
the ontology vocabulary, the decision schema, the serialised FACT set and, after a rejected
candidate, the rendered ``[repair]`` section at ``$repair`` (put it near the end: everything
before it is the same on every attempt of a decision, so llama.cpp reuses its KV cache).
"""

from __future__ import annotations

import json
import string
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError

PLAN_FIELDS = frozenset({
    "tasks", "primitives", "arms", "classes", "attributes", "relations", "schema", "facts",
    "object_ids", "repair",
})
REPAIR_FIELDS = frozenset({"candidate", "violations"}) | (PLAN_FIELDS - {"repair"})


def default_prompt_path() -> Path:
    """The packaged template, ``agrilogic/prompts/plan.txt``."""
    return Path(__file__).resolve().parents[2] / "prompts" / "plan.txt"


@dataclass(frozen=True)
class Feedback:
    """What a repair prompt tells the model about its previous candidate.

    Attributes:
        candidate: the previous raw output (shown verbatim, truncated by the caller if needed).
        messages: one line per problem (parse error or violation message).
    """

    candidate: str
    messages: tuple[str, ...]


def _check_fields(where: str, section: str, text: str, allowed: frozenset[str]) -> None:
    template = string.Template(text)
    if not template.is_valid():
        raise InputError(where, f"[{section}] has a malformed $placeholder")
    unknown = sorted(set(template.get_identifiers()) - allowed)
    if unknown:
        raise InputError(
            where,
            f"[{section}] uses unknown placeholder(s) {', '.join('$' + u for u in unknown)} "
            f"(known: {', '.join('$' + a for a in sorted(allowed))})",
        )


@dataclass(frozen=True)
class PromptTemplate:
    """A loaded, checked template.

    Attributes:
        plan: the ``[plan]`` section text.
        repair: the ``[repair]`` section text.
        source: where it was read from (for messages and logs).
    """

    plan: str
    repair: str
    source: str

    @staticmethod
    def load(path: str | Path | None = None) -> PromptTemplate:
        """Read and check a template file (the packaged one by default).

        Raises:
            InputError: unreadable file, a missing section, or an unknown placeholder.
        """
        where = Path(path) if path else default_prompt_path()
        try:
            raw = where.read_text(encoding="utf-8")
        except OSError as exc:
            raise InputError(str(where), f"cannot read prompt template ({exc.strerror})") from exc
        return PromptTemplate.parse(raw, str(where))

    @staticmethod
    def parse(raw: str, source: str = "<prompt>") -> PromptTemplate:
        """Split ``raw`` into its sections and check their placeholders (see :meth:`load`)."""
        sections: dict[str, list[str]] = {}
        current: list[str] | None = None
        for line in raw.splitlines():
            if line.startswith("#"):
                continue
            header = line.strip()
            if header in ("[plan]", "[repair]"):
                current = sections.setdefault(header[1:-1], [])
                continue
            if current is None:
                if header:
                    raise InputError(source, "text before the first [plan]/[repair] header")
                continue
            current.append(line)
        for name in ("plan", "repair"):
            if name not in sections:
                raise InputError(source, f"missing the [{name}] section")
        plan = "\n".join(sections["plan"]).strip("\n") + "\n"
        repair = "\n".join(sections["repair"]).strip("\n")
        _check_fields(source, "plan", plan, PLAN_FIELDS)
        _check_fields(source, "repair", repair, REPAIR_FIELDS)
        return PromptTemplate(plan=plan, repair=repair, source=source)

    def render(self, context: Mapping[str, str], feedback: Feedback | None = None) -> str:
        """The prompt for one attempt.

        Args:
            context: values for every ``[plan]`` placeholder except ``repair``
                (see :func:`prompt_context`).
            feedback: the previous candidate and its problems, or None on the first attempt.
        """
        repair = ""
        if feedback is not None:
            repair = "\n" + string.Template(self.repair).safe_substitute(
                dict(context),
                candidate=feedback.candidate.strip() or "(empty output)",
                violations="\n".join(f"- {m}" for m in feedback.messages),
            )
        return string.Template(self.plan).safe_substitute(dict(context), repair=repair)


def prompt_context(
    ontology: Any, facts_text: str, object_ids: Sequence[int], schema: Mapping[str, Any]
) -> dict[str, str]:
    """The ``[plan]`` placeholder values for one decision (everything but ``$repair``).

    Args:
        ontology: an :class:`agrilogic.ontology.Ontology`.
        facts_text: the FACT set serialised for prompts (``FactSet.to_text()``).
        object_ids: the FACT object ids.
        schema: the decision JSON Schema (rendered compactly at ``$schema``).
    """
    return {
        "tasks": "|".join(ontology.tasks),
        "primitives": "|".join(ontology.primitives),
        "arms": "|".join(ontology.arms),
        "classes": "|".join(ontology.classes),
        "attributes": "|".join(ontology.attribute_tokens),
        "relations": "|".join(ontology.relations),
        "schema": json.dumps(schema, separators=(",", ":"), sort_keys=False),
        "facts": facts_text.rstrip("\n"),
        "object_ids": id_ranges(object_ids),
    }


def id_ranges(ids: Sequence[int]) -> str:
    """Ids as sorted runs, ``1-25,31,40-42``: a scene's ids are mostly consecutive, and each
    id costs a CPU model one to three tokens to read."""
    runs: list[list[int]] = []
    for i in sorted(set(ids)):
        if runs and i == runs[-1][1] + 1:
            runs[-1][1] = i
        else:
            runs.append([i, i])
    return ",".join(str(a) if a == b else f"{a}-{b}" if b > a + 1 else f"{a},{b}" for a, b in runs)
