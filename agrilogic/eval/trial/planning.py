"""Plan one trial with each planner (rules, asp, llm) on the same admitted FACTs: the planner that
:func:`agrilogic.planners.factory.make_planner` builds (the one ``agrilogic plan`` runs), its typed result read into
a :class:`Decision` -- every attempt with its :class:`~agrilogic.violation.Violation` tuple, the accepted
:class:`~agrilogic.plan.Plan` or a typed :class:`Failure` -- written once, as typed JSON, when the record is built."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from agrilogic.eval.records.trial_json import AttemptJson, FailureJson
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.resources import MODEL_CACHE, Modules, llm_backend
from agrilogic.eval.trial.spec import PlannerSpec
from agrilogic.facts import FactSet
from agrilogic.jsonio import JsonObject, JsonValue
from agrilogic.plan import Plan, PlanJson
from agrilogic.planners.base import BaselineTrace, LanguageModelExtras, PlannerResult, RuleExtras, SolverExtras
from agrilogic.planners.factory import PlannerConfig, make_planner
from agrilogic.planners.llm import LLMOptions
from agrilogic.planners.llm.backend import Backend, Generation, GenerationRequest
from agrilogic.planners.llm.loop import Attempt
from agrilogic.planners.rules import RulePlanner
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult, Verifier
from agrilogic.violation import Violation, ViolationJson

#: Where planning stopped without a plan (the record's ``failure.stage``).
FailureStage = Literal["planner", "verify", "feasibility", "parse", "timeout", "repair_budget"]
AttemptKind = Literal["generate", "repair"]
#: The solver planner's re-plan, as its attempt record says it.
REPLAN = "re-plan with the infeasible primitives forbidden"


def violation_json(v: Violation) -> ViolationJson:
    out = v.to_json()
    out.setdefault("args", list(v.objects))
    return out


@dataclass(frozen=True)
class TrialAttempt:
    """One attempt as the trial record logs it: the candidate, its verdict (None: nothing parsed).

    ``candidate``: the parsed JSON candidate as stored (None when it did not parse or was too long
    to repeat beside ``raw``); ``tokens``/``times_s``: the language model's (in, out) tokens and
    (generation, verification) wall times.
    """

    index: int
    kind: AttemptKind
    candidate: PlanJson | JsonValue
    check: CheckResult | None
    parse_error: str | None = None
    prompt: str | None = None
    raw: str | None = None
    repair: str | None = None
    latency_s: float = 0.0
    tokens: tuple[int, int] | None = None
    times_s: tuple[float, float] | None = None

    @property
    def violations(self) -> tuple[Violation, ...]:
        return () if self.check is None else self.check.violations

    @property
    def stored_plan(self) -> PlanJson | JsonObject | None:
        return self.candidate if isinstance(self.candidate, dict) else None

    def to_json(self) -> AttemptJson:
        out: AttemptJson = {
            "index": self.index, "kind": self.kind, "prompt": self.prompt, "raw": self.raw,
            "parse": {"ok": self.parse_error is None, "plan": self.stored_plan, "error": self.parse_error},
            "violations": [violation_json(v) for v in self.violations],
            "hallucinated": bool(self.check is not None and self.check.hallucination),
            "repair": self.repair, "latency_s": round(max(0.0, self.latency_s), 6)}
        if self.tokens is not None:
            out["tokens_in"], out["tokens_out"] = self.tokens
        if self.times_s is not None:
            out["generation_s"], out["verification_s"] = (round(t, 6) for t in self.times_s)
        return out


@dataclass(frozen=True)
class Failure:
    """Why a planner gave no plan: the stage (typed, set where it is known) and one line."""

    stage: FailureStage
    message: str

    def to_json(self) -> FailureJson:
        return {"stage": self.stage, "message": self.message}


@dataclass(frozen=True)
class Decision:
    """What planning produced for one planner: attempts, the accepted plan or the failure.

    Attributes:
        final: the final candidate's verdict (None: nothing parsed).
        written: the accepted plan as the language model wrote it (the record keeps it so).
        extra: the record's ``planner_extra``.
    """

    attempts: tuple[TrialAttempt, ...]
    plan: Plan | None
    failure: Failure | None
    final: CheckResult | None
    hallucination: bool
    extra: Mapping[str, JsonValue] = field(default_factory=dict)
    written: PlanJson | None = None

    @property
    def plan_json(self) -> PlanJson | None:
        """The accepted plan as the trial record keeps it."""
        if self.plan is None:
            return None
        return PlanJson(**self.written) if self.written is not None else self.plan.to_json()

    def attempts_json(self) -> list[AttemptJson]:
        return [a.to_json() for a in self.attempts]


def errors_of(check: CheckResult, category: str) -> list[Violation]:
    return [v for v in check.violations if v.is_error and v.category == category]


def plan_trial(pspec: PlannerSpec, mode: str, seed: int, facts: FactSet, rules: RuleSet, verifier: Verifier,
               screening: Screening | None, modules: Modules,
               baseline: tuple[BaselineTrace, Plan] | None = None) -> Decision:
    """Plan with ``pspec`` (``mode``: the ``--confidence`` mode) on ``facts``, screening with the
    motion gate inside the planner; ``baseline``: Algorithm 1's decision on these same FACTs,
    already solved (the trial's baseline), which the rule planner verifies instead of solving again."""
    config = PlannerConfig(pspec.name, mode)
    if pspec.name == "llm":  # its options and backend (the one process-wide model, a fixed start state)
        fields = _llm_fields(pspec, seed)
        config = dataclasses.replace(config, llm=LLMOptions(**fields),
                                     backend=PrefixCachedBackend(llm_backend(fields), facts.to_text()))
    planner = make_planner(config, rules, verifier, screening.callback if screening is not None else None)
    before = screening.seconds if screening is not None else 0.0
    t0 = time.perf_counter()
    if baseline is not None and isinstance(planner, RulePlanner):
        result = planner.verified(facts, *baseline)
    else:
        result = planner.plan(facts)
    elapsed = time.perf_counter() - t0
    gate_s = (screening.seconds - before) if screening is not None else 0.0
    extras = result.extras
    if isinstance(extras, RuleExtras):
        # Algorithm 1's solve, when the baseline's is reused, is the trial's "baseline" time
        modules.add("plan", 0.0 if baseline is not None else elapsed - gate_s)
        if baseline is not None:
            modules.add("verify", elapsed - gate_s)
        return _rules(result, extras, elapsed)
    if isinstance(extras, SolverExtras):
        modules.add("plan", elapsed - gate_s)
        return _solver(result, extras, facts, verifier)
    if isinstance(extras, LanguageModelExtras):
        return _language_model(result, extras, gate_s, modules)
    raise TypeError(f"planner {result.planner!r} gave no extras record")


def _rules(result: PlannerResult, extras: RuleExtras, elapsed_s: float) -> Decision:
    """Algorithm 1, verified, then screened (the rule planner cannot re-plan: the gate's
    violations join its one verdict)."""
    check, plan = result.verification, result.plan
    assert check is not None and plan is not None  # the rule planner always decides and verifies
    extra = {"trace": extras.trace.to_json()}
    attempts = (TrialAttempt(0, "generate", plan.to_json(), check, latency_s=elapsed_s),)
    rule_errors = [v for v in check.errors if v.category != "feasibility"]  # the gate ran only on a valid plan
    if rule_errors:
        msg = "; ".join(v.message for v in check.errors) or "rejected"
        return Decision(attempts, None, Failure("verify", f"the rule plan is invalid: {msg}"), check,
                        check.hallucination, extra)
    return Decision(attempts, plan, None, check, check.hallucination, extra)


def _solver(result: PlannerResult, extras: SolverExtras, facts: FactSet, verifier: Verifier) -> Decision:
    """The solver planner; each motion-gate rejection is a logged re-plan ("repair") attempt."""
    attempts: list[TrialAttempt] = []
    for k, r in enumerate(extras.replans):
        # verified for the record: a valid-by-construction plan may still carry the checks' warnings
        replanned = verifier.check_plan(facts, r.plan, extra=r.violations)
        attempts.append(TrialAttempt(k, "generate" if k == 0 else "repair", r.plan.to_json(), replanned,
                                     repair=REPLAN))
    extra: dict[str, JsonValue] = {"cost": None if extras.cost is None else list(extras.cost),
                             "preferences": dict(extras.preferences)}
    if extras.fallback:  # why the plan is not the most preferred decision
        extra["fallback"] = extras.fallback
    if result.plan is None:
        reason = str(result.failure or "no plan")
        final = attempts[-1].check if attempts else None
        return Decision(tuple(attempts), None, Failure("feasibility" if attempts else "planner", reason), final,
                        bool(final is not None and final.hallucination), extra)
    check = result.verification
    attempts.append(TrialAttempt(len(attempts), "generate" if not attempts else "repair", result.plan_json, check))
    if check is None or not check.valid:
        return Decision(tuple(attempts), None, Failure("verify", "the solver's plan failed verification"), check,
                        bool(check is not None and check.hallucination), extra)
    return Decision(tuple(attempts), result.plan, None, check, check.hallucination, extra)


def _language_model(result: PlannerResult, extras: LanguageModelExtras, gate_s: float, modules: Modules) -> Decision:
    """Algorithm 2 with the language model: every attempt with its prompt, answer and repair."""
    loop = tuple(a for a in extras.attempts if isinstance(a, Attempt))
    if len(loop) != len(extras.attempts):
        raise TypeError("the language-model planner's attempts must be agrilogic.planners.llm.loop.Attempt")
    n = len(loop)
    attempts = []
    for k, a in enumerate(loop):
        repair = "\n".join(f"- {p}" for p in a.problems()) if k + 1 < n else None
        attempts.append(TrialAttempt(k, "generate" if k == 0 else "repair", a.stored_plan, a.verification,
                                     a.parse_error, a.prompt, a.raw, repair, a.generation_s + a.verification_s,
                                     (a.tokens_in, a.tokens_out), (a.generation_s, a.verification_s)))
    modules.add("plan", sum(a.generation_s for a in loop[:1]))
    if n > 1:
        modules.add("repair", sum(a.generation_s for a in loop[1:]), calls=n - 1)
    modules.add("verify", max(0.0, sum(a.verification_s for a in loop) - gate_s), calls=n)
    extra = {"repairs": extras.repairs, "tokens_out": sum(a.tokens_out for a in loop),
             "tokens_in": sum(a.tokens_in for a in loop)}
    if result.plan is not None:
        return Decision(tuple(attempts), result.plan, None, result.verification, extras.hallucination, extra,
                        result.written)
    last = loop[-1] if loop else None
    stage: FailureStage
    if last is None:
        stage = "planner"
    elif last.parse_failure is not None:
        stage = "timeout" if last.parse_failure == "timeout" else "parse"
    elif last.verification is not None and last.verification.errors and all(
            v.category == "feasibility" for v in last.verification.errors):
        stage = "feasibility"
    else:
        stage = "repair_budget" if n > 1 else "verify"
    final = last.verification if last is not None else None
    return Decision(tuple(attempts), None, Failure(stage, result.failure or "no plan"), final,
                    extras.hallucination, extra)


class PrefixCachedBackend:
    """The language-model backend with a deterministic start state for every decision.

    llama.cpp reuses the KV cache of the previous prompt's common prefix. Left alone, the
    state a decision starts from would depend on which trial the worker ran before, and the
    same trial could sample differently in a serial and a parallel run. So the first attempt of
    each decision starts from one fixed state: the prompt's text before the FACTs (the same for
    every scene), evaluated once per process from an empty cache and saved; later decisions load
    it. Repairs of the same decision then reuse the cache as usual.
    """

    def __init__(self, inner: Backend, facts_text: str) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", type(inner).__name__)
        self.model_path = getattr(inner, "model_path", None)
        self.facts_text = facts_text
        self._first = True
        if hasattr(inner, "grammar"):
            self.grammar = inner.grammar

    def generate(self, request: GenerationRequest) -> Generation:
        if self._first:
            self._first = False
            self._restore(request.prompt)
        return self.inner.generate(request)

    def _restore(self, prompt: str) -> None:
        llm = getattr(self.inner, "llm", None)
        if llm is None or not hasattr(llm, "reset"):
            return  # an HTTP backend: nothing local to reset
        llm.reset()
        cut = prompt.find(self.facts_text)
        tokens = getattr(self.inner, "prompt_tokens", None)  # the in-process backend's tokenizer
        if cut <= 0 or tokens is None or not all(hasattr(llm, a) for a in ("save_state", "load_state", "eval")):
            return
        full, head = tokens(prompt), tokens(prompt[:cut])
        n = 0
        for a, b in zip(full, head, strict=False):
            if a != b:
                break
            n += 1
        n -= 1  # keep the boundary token out: it may merge differently with what follows
        if n < 8:
            return
        key = ("llm-prefix", id(llm), tuple(full[:n]))
        state = MODEL_CACHE.get(key)
        if state is None:
            llm.eval(list(key[2]))
            MODEL_CACHE[key] = llm.save_state()
        else:
            llm.load_state(state)


def _llm_fields(pspec: PlannerSpec, seed: int) -> dict[str, Any]:
    """The campaign's language-model options: the spec's, its decoding and the trial's seed, no log."""
    opts = {k: v for k, v in pspec.llm.items() if k in {f.name for f in dataclasses.fields(LLMOptions)}}
    opts.update(decoding=pspec.decoding or "free", seed=int(seed), log_path=None)
    return opts
