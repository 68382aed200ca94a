"""Algorithm 2's verify-and-repair loop, independent of any backend.

Each attempt: generate → parse (JSON) → verify (schema, then the clingo checks; the verifier
is the only judge of validity) → optional feasibility gate.  Any error — a backend fault, empty,
truncated or non-JSON output, a schema/fact/precondition/sequence/feasibility violation of
severity ``error`` — rejects the candidate and, while repairs remain, re-prompts with the
candidate and its problems.  After ``1 + max_repairs`` rejected attempts the decision is a
planning failure with the reasons; a rejected candidate is never returned as a plan.

Hallucination (paper Section 4.2) is trial-level: set when ANY attempt cited an object id,
attribute or relation that is not in the FACT set (the verifier's ``fact`` category).
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

from agrilogic.errors import AgrilogicError, BackendError, printable
from agrilogic.planners.base import FeasibilityCallback
from agrilogic.planners.llm import strict_json
from agrilogic.planners.llm.backend import BackendTimeout, Generation
from agrilogic.planners.llm.prompt import Feedback
from agrilogic.planners.llm_options import DEFAULT_MAX_REPAIRS
from agrilogic.scene import Scene
from agrilogic.verify import CheckResult
from agrilogic.violation import Violation, excerpt

#: How much of a rejected candidate is quoted back in a repair prompt [characters].
MAX_QUOTED_CHARS = 600
#: Longest problem line (a violation message, a parse error) echoed in a repair prompt or a
#: failure reason [characters]; the verifier's own messages are a few hundred at most.
MAX_PROBLEM_CHARS = 1000
#: Most problem lines echoed in one repair prompt or failure reason; the rest are counted.
MAX_PROBLEMS = 16
#: A parsed candidate is stored beside its raw text only when the raw text is at most this
#: long [characters]; a longer one is stored once, as ``raw`` (a plan of 8 actions is ~700).
MAX_STORED_PLAN_CHARS = 16 * 1024

#: Why an attempt has no parsed candidate: the backend's deadline passed, another backend fault,
#: output stopped by the token bound, or output that is not one usable JSON value.
ParseFailure = Literal["timeout", "backend", "length", "unparsed"]

#: (prompt, attempt index) -> Generation; raises BackendError on a fault.
Generate = Callable[[str, int], Generation]
#: (feedback or None) -> prompt text.
RenderPrompt = Callable[[Feedback | None], str]
#: (parsed plan JSON) -> the verifier's verdict.
Check = Callable[[Any], CheckResult]
#: (plan, admitted scene) -> feasibility violations (category "feasibility").
FeasibilityGate = FeasibilityCallback


@dataclass(frozen=True)
class Attempt:
    """One generation and its verdict.

    Attributes:
        index: 0 for the first candidate, k for the k-th repair.
        prompt: the prompt text sent (the rendered template).
        raw: the generated text ("" after a backend fault).
        plan: the parsed JSON value, or None when it did not parse.
        parse_error: one line saying why there is no parsed value (fault, empty, not JSON ...).
        verification: the verdict (feasibility violations merged in), or None if not verified.
        tokens_in, tokens_out: prompt and generated tokens.
        generation_s, verification_s: wall time of the backend call / of verification [s].
        parse_failure: the kind of ``parse_error`` (None when the candidate parsed).
    """

    index: int
    prompt: str
    raw: str
    plan: Any | None
    parse_error: str | None
    verification: CheckResult | None
    tokens_in: int = 0
    tokens_out: int = 0
    generation_s: float = 0.0
    verification_s: float = 0.0
    parse_failure: ParseFailure | None = None

    @property
    def accepted(self) -> bool:
        return self.verification is not None and self.verification.valid

    @property
    def hallucination(self) -> bool:
        return self.verification is not None and self.verification.hallucination

    @property
    def violations(self) -> tuple[Violation, ...]:
        return self.verification.violations if self.verification is not None else ()

    @property
    def stored_plan(self) -> Any | None:
        """The parsed candidate as records store it: None when ``raw`` is over
        :data:`MAX_STORED_PLAN_CHARS` (the model's output is then stored once, as ``raw``)."""
        return self.plan if len(self.raw) <= MAX_STORED_PLAN_CHARS else None

    def problems(self) -> tuple[str, ...]:
        """One line per reason this attempt was rejected (empty when accepted), bounded: each line
        at most :data:`MAX_PROBLEM_CHARS`, at most :data:`MAX_PROBLEMS` lines and one counting the rest."""
        if self.parse_error is not None:
            return bounded_lines([self.parse_error])
        return bounded_lines([f"[{v.category}/{v.code}] {v.message}" for v in self.violations if v.is_error])

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"attempt": self.index, "prompt": self.prompt, "raw": self.raw}
        if self.parse_error is not None:
            out["parse_error"] = self.parse_error
        else:
            out["plan"] = self.stored_plan
            if self.stored_plan is None and self.plan is not None:
                out["plan_omitted"] = (f"the parsed candidate is not repeated: raw holds it "
                                       f"({len(self.raw)} characters, over {MAX_STORED_PLAN_CHARS})")
        out.update(
            accepted=self.accepted, hallucination=self.hallucination,
            violations=[v.to_json() for v in self.violations],
            tokens_in=self.tokens_in, tokens_out=self.tokens_out,
            generation_s=round(self.generation_s, 6), verification_s=round(self.verification_s, 6),
        )
        return out


@dataclass(frozen=True)
class LoopResult:
    """The outcome of one decision.

    Attributes:
        plan: the accepted plan as the model wrote it (parsed JSON), or None (then ``failure``
            says why); its typed form is ``verification.plan``.
        verification: the accepted plan's verdict; on failure the last verdict, if any.
        attempts: every attempt, in order.
        hallucination: the trial-level flag (any attempt cited a non-FACT).
        failure: None, or a one-line reason naming the last attempt's problems.
    """

    plan: dict[str, Any] | None
    verification: CheckResult | None
    attempts: tuple[Attempt, ...]
    hallucination: bool
    failure: str | None

    @property
    def repairs(self) -> int:
        return max(len(self.attempts) - 1, 0)


def parse_candidate(raw: str) -> tuple[Any | None, str | None]:
    """The JSON value of a candidate, or (None, reason).

    The whole output must be one strict JSON value (surrounding whitespace and one Markdown
    code fence are allowed) within the bounds of :mod:`.strict_json` (no ``NaN``/``Infinity``,
    no out-of-range number, bounded nesting); any other text makes it a non-plan.
    """
    text = raw.strip()
    if text.startswith("```"):
        text = text.split("\n", 1)[1] if "\n" in text else ""
        text = text.removesuffix("```").strip()
    if not text:
        return None, "empty output: no JSON plan was generated"
    try:
        return strict_json.loads(text), None
    except json.JSONDecodeError as exc:
        what = "text after the JSON value" if exc.msg == "Extra data" else exc.msg
        return None, f"not JSON: {what} (line {exc.lineno}, column {exc.colno})"
    except strict_json.JsonRejected as exc:
        return None, f"not a usable JSON value: {exc}"


def bounded_lines(lines: list[str]) -> tuple[str, ...]:
    """At most :data:`MAX_PROBLEMS` lines, each at most :data:`MAX_PROBLEM_CHARS` with no terminal
    control character (:func:`~agrilogic.errors.printable`), and one line counting those left out."""
    kept = tuple(printable(excerpt(line, MAX_PROBLEM_CHARS)) for line in lines[:MAX_PROBLEMS])
    if len(lines) > MAX_PROBLEMS:
        kept += (f"... and {len(lines) - MAX_PROBLEMS} more problem(s)",)
    return kept


def _quote(raw: str) -> str:
    # split() on a 7 MB answer would copy all of it: only the quoted part is ever needed
    text = " ".join(raw[:4 * MAX_QUOTED_CHARS].split())
    return text if len(text) <= MAX_QUOTED_CHARS and len(raw) <= 4 * MAX_QUOTED_CHARS else (
        text[:MAX_QUOTED_CHARS] + " ...")


def _gate(check: CheckResult, scene: Scene, gate: FeasibilityGate) -> CheckResult:
    if check.plan is None:
        return check
    try:
        found = tuple(gate(check.plan, scene))
    except AgrilogicError as exc:
        found = (Violation("feasibility", "error", "feasibility_gate_failed",
                           f"the feasibility gate failed: {exc.one_line()}"),)
    if not found:
        return check
    merged = check.violations + found
    return dataclasses.replace(
        check, valid=not any(v.is_error for v in merged), violations=merged
    )


def run_loop(
    generate: Generate,
    render: RenderPrompt,
    check: Check,
    *,
    max_repairs: int = DEFAULT_MAX_REPAIRS,
    feasibility: FeasibilityGate | None = None,
    scene: Scene | None = None,
    hint: Callable[[Any], str | None] | None = None,
) -> LoopResult:
    """Algorithm 2, steps 1–7: generate, verify, repair up to ``max_repairs`` times.

    Args:
        generate: the backend call ``(prompt, attempt index)``; a :class:`BackendError` is a
            failed attempt.
        render: builds the prompt, given the previous attempt's feedback (None at first).
        check: the verifier bound to this FACT set.
        max_repairs: repairs after the first candidate (the paper: 3).
        feasibility: optional gate run on verifier-valid plans; its errors reject the plan.
        scene: the admitted scene, passed to the gate with the typed plan (needed with ``feasibility``).
        hint: optional extra repair line for a rejected, parsed candidate (e.g. the nearest
            valid plan); off by default so the paper's repair protocol stays as published.

    Returns:
        A :class:`LoopResult`; its ``plan`` is set only for a candidate the verifier (and the
        gate) accepted.
    """
    if max_repairs < 0:
        raise ValueError(f"max_repairs must be >= 0, got {max_repairs}")
    attempts: list[Attempt] = []
    feedback: Feedback | None = None
    for index in range(max_repairs + 1):
        prompt = render(feedback)
        attempt = _attempt(index, prompt, generate, check, feasibility, scene)
        attempts.append(attempt)
        flagged = any(a.hallucination for a in attempts)
        if attempt.accepted:
            assert attempt.verification is not None
            return LoopResult(attempt.plan, attempt.verification, tuple(attempts), flagged, None)
        extra = hint(attempt.plan) if hint is not None and attempt.plan is not None else None
        feedback = Feedback(_quote(attempt.raw),
                            attempt.problems() + ((excerpt(extra, MAX_PROBLEM_CHARS),) if extra else ()))
    last = attempts[-1]
    reason = (
        f"no valid plan after {len(attempts)} attempt(s) ({max_repairs} repair(s)); "
        f"last: {'; '.join(last.problems()) or 'rejected'}"
    )
    return LoopResult(
        None, last.verification, tuple(attempts), any(a.hallucination for a in attempts), reason
    )


def _attempt(
    index: int,
    prompt: str,
    generate: Generate,
    check: Check,
    feasibility: FeasibilityGate | None,
    scene: Scene | None,
) -> Attempt:
    started = time.perf_counter()
    try:
        gen = generate(prompt, index)
    except BackendError as exc:
        elapsed = time.perf_counter() - started
        return Attempt(index, prompt, "", None, f"backend: {exc.one_line()}", None, generation_s=elapsed,
                       parse_failure="timeout" if isinstance(exc, BackendTimeout) else "backend")
    plan, error = parse_candidate(gen.text)
    kind: ParseFailure = "unparsed"
    if error is not None and gen.finish_reason == "length":
        error = f"output over the length bound: stopped after {gen.tokens_out} tokens ({error})"
        kind = "length"
    if error is not None:
        return Attempt(index, prompt, gen.text, None, error, None, gen.tokens_in,
                       gen.tokens_out, gen.generation_s, parse_failure=kind)
    started = time.perf_counter()
    verdict = check(plan)
    if verdict.valid and feasibility is not None:
        if scene is None:
            raise ValueError("run_loop needs the scene to run the feasibility gate")
        verdict = _gate(verdict, scene, feasibility)
    verification_s = time.perf_counter() - started
    return Attempt(index, prompt, gen.text, plan, None, verdict, gen.tokens_in, gen.tokens_out,
                   gen.generation_s, verification_s)
