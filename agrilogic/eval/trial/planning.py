"""Plan one trial with each planner (rules, asp, llm) on the same admitted FACTs, recording every
attempt, its violations and the feasibility screening, in the trial record's shape."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.resources import MODEL_CACHE, Modules, llm_backend
from agrilogic.eval.trial.spec import PlannerSpec
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.llm import LLMOptions, LLMPlanner
from agrilogic.planners.rules import RulePlanner
from agrilogic.violation import Violation


# ---------------------------------------------------------------------------------------------
# Planning
# ---------------------------------------------------------------------------------------------
def violation_json(v: Violation) -> dict[str, Any]:
    out = v.to_json()
    out.setdefault("args", list(v.objects))
    return out


def _violation_from_json(v: Mapping[str, Any]) -> Violation:
    return Violation(v["category"], v["severity"], v["code"], v["message"], tuple(v.get("objects", ())),
                     v.get("rule", ""), v.get("step"), v.get("detail"))


def _attempt(index: int, kind: str, prompt: str | None, raw: str | None, plan: Any, error: str | None,
             check: Any, repair: str | None = None, latency_s: float = 0.0) -> dict[str, Any]:
    return {"index": index, "kind": kind, "prompt": prompt, "raw": raw,
            "parse": {"ok": error is None, "plan": plan if isinstance(plan, dict) else None, "error": error},
            "violations": [] if check is None else [violation_json(v) for v in check.violations],
            "hallucinated": bool(check is not None and check.hallucination),
            "repair": repair, "latency_s": round(max(0.0, latency_s), 6)}


@dataclass
class Decision:
    """What planning produced for one planner: attempts, the accepted plan or the failure."""

    attempts: list[dict[str, Any]]
    plan: dict[str, Any] | None
    failure: dict[str, str] | None
    final: Any  # the final candidate's CheckResult (None: nothing parsed)
    hallucination: bool
    extra: dict[str, Any] = field(default_factory=dict)


def errors_of(check: Any, category: str) -> list[Violation]:
    return [v for v in check.violations if v.is_error and v.category == category]


def plan_rules(facts: Any, rules: Any, verifier: Any, screening: Screening | None,
               modules: Modules) -> Decision:
    """Algorithm 1, verified; then (not inside planning: the rule planner cannot re-plan) screened."""
    planner = RulePlanner(rules, verifier)
    t0 = time.perf_counter()
    trace, typed = planner.decide(facts)
    plan = typed.to_json()  # the trial record keeps plan JSON
    modules.add("plan", time.perf_counter() - t0)
    with modules.timed("verify"):
        check = verifier.check(facts, plan)
    extra = {"trace": trace.to_json()}
    attempts = [_attempt(0, "generate", None, None, plan, None, check, latency_s=time.perf_counter() - t0)]
    if not check.valid:
        msg = "; ".join(v.message for v in check.errors) or "rejected"
        return Decision(attempts, None, {"stage": "verify", "message": f"the rule plan is invalid: {msg}"},
                        check, check.hallucination, extra)
    if screening is not None:
        found = screening.violations(plan)
        if found:
            check = verifier.merged(check, found)  # the gate's violations join the one verdict
            attempts[0]["violations"] = [violation_json(v) for v in check.violations]
    return Decision(attempts, plan, None, check, check.hallucination, extra)


def plan_asp(facts: Any, rules: Any, verifier: Any, screening: Screening | None, scene_json: Mapping[str, Any],
             modules: Modules, group: str = "planner") -> Decision:
    """The solver planner; each motion-gate rejection is a logged re-plan ("repair") attempt.

    ``group``: the rule group it plans with (``planner_conservative`` with ``--confidence conservative``).
    """
    callback = screening.callback if screening is not None else None
    planner = AspPlanner(rules, verifier, feasibility=callback, group=group)
    before = screening.seconds if screening is not None else 0.0
    t0 = time.perf_counter()
    result = planner.plan(facts)
    total = time.perf_counter() - t0
    gate_s = (screening.seconds - before) if screening is not None else 0.0
    modules.add("plan", total - gate_s)
    replans = [r.to_json() for r in result.replans]
    attempts = []
    for k, r in enumerate(replans):
        check = verifier.check(facts, r["plan"], extra=[_violation_from_json(v) for v in r["violations"]])
        attempts.append(_attempt(k, "generate" if k == 0 else "repair", None, None, r["plan"], None, check,
                                 repair="re-plan with the infeasible primitives forbidden"))
    extra: dict[str, Any] = {"cost": None if result.cost is None else list(result.cost),
             "preferences": None if result.preferences is None else dict(result.preferences)}
    if result.fallback:  # why the plan is not the most preferred decision
        extra["fallback"] = result.fallback
    if result.plan is None:
        reason = str(result.failure or "no plan")
        stage = "feasibility" if replans else "planner"
        final = None
        if attempts:
            last = replans[-1]
            final = verifier.check(facts, last["plan"], extra=[_violation_from_json(v) for v in last["violations"]])
        return Decision(attempts, None, {"stage": stage, "message": reason}, final,
                        bool(final is not None and final.hallucination), extra)
    check = result.verification
    attempts.append(_attempt(len(attempts), "generate" if not attempts else "repair", None, None,
                             result.plan_json, None, check))
    if check is None or not check.valid:
        return Decision(attempts, None, {"stage": "verify", "message": "the solver's plan failed verification"},
                        check, bool(check is not None and check.hallucination), extra)
    return Decision(attempts, result.plan_json, None, check, check.hallucination, extra)


class PrefixCachedBackend:
    """The language-model backend with a deterministic start state for every decision.

    llama.cpp reuses the KV cache of the previous prompt's common prefix. Left alone, the
    state a decision starts from would depend on which trial the worker ran before, and the
    same trial could sample differently in a serial and a parallel run. So the first attempt of
    each decision starts from one fixed state: the prompt's text before the FACTs (the same for
    every scene), evaluated once per process from an empty cache and saved; later decisions load
    it. Repairs of the same decision then reuse the cache as usual.
    """

    def __init__(self, inner: Any, facts_text: str) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", type(inner).__name__)
        self.model_path = getattr(inner, "model_path", None)
        self.facts_text = facts_text
        self._first = True
        if hasattr(inner, "grammar"):
            self.grammar = inner.grammar

    def generate(self, request: Any) -> Any:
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
        if cut <= 0 or not all(hasattr(llm, a) for a in ("save_state", "load_state", "eval")):
            return
        full = self.inner.prompt_tokens(prompt)
        head = self.inner.prompt_tokens(prompt[:cut])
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


def plan_llm(facts: Any, verifier: Any, spec: PlannerSpec, seed: int, screening: Screening | None,
             scene_json: Mapping[str, Any], modules: Modules) -> Decision:
    """Algorithm 2 with the language model; the KV cache is cleared first (determinism)."""
    opts = {k: v for k, v in spec.llm.items() if k in {f.name for f in dataclasses.fields(LLMOptions)}}
    opts.update(decoding=spec.decoding or "free", seed=int(seed), log_path=None)
    backend = PrefixCachedBackend(llm_backend(opts), facts.to_text())
    callback = screening.callback if screening is not None else None
    planner = LLMPlanner(LLMOptions(**opts), backend=backend, verifier=verifier, feasibility=callback)
    before = screening.seconds if screening is not None else 0.0
    outcome = planner.decide(facts)
    gate_s = (screening.seconds - before) if screening is not None else 0.0
    attempts = []
    n = len(outcome.attempts)
    gen_first = gen_repair = verify_s = 0.0
    for k, a in enumerate(outcome.attempts):
        if k == 0:
            gen_first += a.generation_s
        else:
            gen_repair += a.generation_s
        verify_s += a.verification_s
        nxt = outcome.attempts[k + 1].prompt if k + 1 < n else None
        repair = None
        if nxt is not None:
            repair = "\n".join(f"- {p}" for p in a.problems())
        d = _attempt(k, "generate" if k == 0 else "repair", a.prompt, a.raw, a.stored_plan, a.parse_error,
                     a.verification, repair=repair, latency_s=a.generation_s + a.verification_s)
        d["tokens_in"], d["tokens_out"] = a.tokens_in, a.tokens_out
        d["generation_s"], d["verification_s"] = round(a.generation_s, 6), round(a.verification_s, 6)
        attempts.append(d)
    modules.add("plan", gen_first)
    if n > 1:
        modules.add("repair", gen_repair, calls=n - 1)
    modules.add("verify", max(0.0, verify_s - gate_s), calls=n)
    extra = {"repairs": outcome.repairs,
             "tokens_out": sum(a.tokens_out for a in outcome.attempts),
             "tokens_in": sum(a.tokens_in for a in outcome.attempts)}
    if outcome.plan is not None:
        return Decision(attempts, outcome.plan, None, outcome.verification, outcome.hallucination, extra)
    last = outcome.attempts[-1] if outcome.attempts else None
    if last is None:
        stage = "planner"
    elif last.parse_error is not None:
        stage = "timeout" if "exceeded" in last.parse_error or "answer within" in last.parse_error else "parse"
    elif last.verification is not None and last.verification.errors and all(
            v.category == "feasibility" for v in last.verification.errors):
        stage = "feasibility"
    else:
        stage = "repair_budget" if n > 1 else "verify"
    final = last.verification if last is not None else None
    return Decision(attempts, None, {"stage": stage, "message": outcome.failure or "no plan"}, final,
                    outcome.hallucination, extra)
