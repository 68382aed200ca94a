"""LLMPlanner: the language-model planner on FACTs, with clingo-verified repair (``--planner llm``).

Wiring only: the backend generates, :mod:`~agrilogic.planners.llm.loop` runs Algorithm 2, the
:class:`~agrilogic.verify.Verifier` (the rules in ``asp/``) decides validity.  Nothing here
judges a plan.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from agrilogic.diagnose import Diagnoser
from agrilogic.errors import AgrilogicError, InputError
from agrilogic.facts import FactSet
from agrilogic.ontology import Ontology
from agrilogic.plan import PlanJson
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import FeasibilityCallback, LanguageModelExtras, PlannerResult
from agrilogic.planners.llm.backend import Backend, Generation, GenerationRequest
from agrilogic.planners.llm.grammar import build_grammar, choice_text, ontology_vocabulary
from agrilogic.planners.llm.http_backend import HttpBackend
from agrilogic.planners.llm.llama_backend import LlamaCppBackend
from agrilogic.planners.llm.loop import LoopResult, run_loop
from agrilogic.planners.llm.prompt import Feedback, PromptTemplate, prompt_context
from agrilogic.planners.llm_options import (
    DECODINGS,
    DEFAULT_MAX_REPAIRS,
    DEFAULT_TIMEOUT_S,
    check_sampling,
    check_threads,
    check_url,
)
from agrilogic.schemas import plan_schema
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier


@dataclass(frozen=True)
class LLMOptions:
    """Configuration of the language-model planner (defaults: the paper's sampling settings).

    Attributes:
        model_path: GGUF file for the in-process backend; None = the embedded Gemma 3 270M.
        url: OpenAI-compatible API base (``http://host:port/v1``); when set, used instead.
        http_model: the ``model`` field sent to the HTTP backend.
        decoding: ``free`` | ``schema`` | ``facts`` | ``choices`` (see :mod:`.grammar`).
        choices: how many solver-ranked valid decisions ``choices`` mode offers.
        repair_fix: add the nearest valid plan (``explain --fix``) to each repair prompt
            (off by default: the paper's repair protocol).
        max_repairs: repairs after the first candidate (paper: 3).
        temperature, top_p: sampling (paper: 0.2, 0.9).
        max_tokens: bound on generated tokens per attempt (paper: 512).
        seed: sampling seed (fixed, for reproducible runs); attempt k uses ``seed + k``.
        timeout_s: per-attempt limit [s] (``--llm-timeout``): the whole HTTP request, or the
            in-process generation (checked after every token).
        n_ctx: context window of the in-process backend [tokens].
        n_threads: CPU threads of the in-process backend (None = half the cores).
        prompt_path: prompt template file; None = ``agrilogic/prompts/plan.txt``.
        log_path: append every decision as one JSON line to this file.
        verbose: show llama.cpp's own log lines on stderr (``--verbose``; hidden by default).
    """

    model_path: str | None = None
    url: str | None = None
    http_model: str = "default"
    decoding: str = "free"
    choices: int = 8
    repair_fix: bool = False
    max_repairs: int = DEFAULT_MAX_REPAIRS
    temperature: float = 0.2
    top_p: float = 0.9
    max_tokens: int = 512
    seed: int = 0
    timeout_s: float = DEFAULT_TIMEOUT_S
    n_ctx: int = 2048
    n_threads: int | None = None
    prompt_path: str | None = None
    log_path: str | None = None
    verbose: bool = False

    def __post_init__(self) -> None:
        if self.decoding not in DECODINGS:
            raise InputError(
                "--decoding", f"{self.decoding!r} is not one of {', '.join(DECODINGS)}"
            )
        if self.choices < 1:
            raise InputError("--choices", f"must be >= 1, got {self.choices}")
        if self.max_repairs < 0:
            raise InputError("--max-repairs", f"must be >= 0, got {self.max_repairs}")
        if self.max_tokens < 1:
            raise InputError("--max-tokens", f"must be >= 1, got {self.max_tokens}")
        if not 0.0 < self.timeout_s < float("inf"):
            raise InputError("--llm-timeout", f"must be a number of seconds > 0, got {self.timeout_s}")
        check_sampling(self.temperature, self.top_p)
        check_threads(self.n_threads)
        if self.url:
            check_url(self.url)


def make_backend(options: LLMOptions) -> Backend:
    """The backend the options name (HTTP when ``url`` is set, else llama.cpp in-process)."""
    if options.url:
        return HttpBackend(options.url, model=options.http_model, timeout_s=options.timeout_s)
    return LlamaCppBackend(
        options.model_path, n_ctx=options.n_ctx, n_threads=options.n_threads,
        timeout_s=options.timeout_s, verbose=options.verbose,
    )


class LLMPlanner:
    """Plans one decision per FACT set with a language model and the verifier.

    Args:
        options: configuration (see :class:`LLMOptions`); or give its fields as keyword
            arguments (``LLMPlanner(verifier=v, **llm_options_from_args(ns))``), not both.
        backend: a ready backend (tests, benchmarks); default: built from ``options`` on first use.
        verifier: the verifier (default: one over ``rules`` and ``ontology``).
        rules: the rule set of the default verifier (default: the packaged ``asp/``).
        ontology: the vocabulary (default: the packaged ontology).
        feasibility: optional gate ``(plan, scene) -> violations`` run on valid plans.
    """

    name = "llm"

    def __init__(
        self,
        options: LLMOptions | None = None,
        *,
        backend: Backend | None = None,
        verifier: Verifier | None = None,
        rules: RuleSet | None = None,
        ontology: Ontology | None = None,
        feasibility: FeasibilityCallback | None = None,
        **option_fields: Any,
    ) -> None:
        if options is not None and option_fields:
            raise TypeError("give LLMOptions or its fields as keywords, not both")
        self.options = options or LLMOptions(**option_fields)
        self.ontology = ontology or (verifier.onto if verifier else Ontology.load())
        self.verifier = verifier or Verifier(rules, self.ontology)
        self.template = PromptTemplate.load(self.options.prompt_path)
        self.schema = plan_schema(self.ontology)
        self.feasibility = feasibility
        self._backend = backend

    @property
    def backend(self) -> Backend:
        """The backend, created on first use (loading a model takes a moment)."""
        if self._backend is None:
            self._backend = make_backend(self.options)
        return self._backend

    def decide(self, facts: FactSet) -> LoopResult:
        """Run Algorithm 2 on one FACT set and return the full loop record (the feasibility gate,
        if any, screens valid candidates in the admitted scene ``facts.scene``).

        Raises:
            BackendError: the backend cannot be created, or the grammar cannot be built
                (faults during generation are recorded attempts, not exceptions).
        """
        opts = self.options
        menu = self._menu(facts) if opts.decoding == "choices" else ()
        grammar = build_grammar(
            opts.decoding, self.schema, facts.object_ids, ontology_vocabulary(self.ontology), menu
        )
        backend = self.backend
        check_grammar = getattr(backend, "grammar", None)
        if grammar is not None and callable(check_grammar):
            check_grammar(grammar.text)  # llama.cpp's parser must accept it before we sample
        fact_text = facts.to_text() + _menu_text(menu)
        # A choices grammar has a finite language, which bounds the length by itself: let the
        # token bound admit the longest choice (a token is at least one character).
        choices = tuple(choice_text(p) for p in menu)
        max_tokens = max([opts.max_tokens, *map(len, choices)])
        context = prompt_context(self.ontology, fact_text, facts.object_ids, self.schema)

        def render(feedback: Feedback | None) -> str:
            return self.template.render(context, feedback)

        def generate(prompt: str, index: int) -> Generation:
            # Attempt k samples with seed + k: reproducible, yet a repair is not forced to
            # replay the rejected candidate token for token.
            return backend.generate(GenerationRequest(
                prompt=prompt, grammar=grammar.text if grammar else None,
                max_tokens=max_tokens, temperature=opts.temperature, top_p=opts.top_p,
                seed=opts.seed + index, choices=choices,
            ))

        return run_loop(
            generate, render, lambda plan: self.verifier.check(facts, plan),
            max_repairs=opts.max_repairs, feasibility=self.feasibility, scene=facts.scene,
            hint=self._fix_hint(facts) if opts.repair_fix else None,
        )

    def _menu(self, facts: FactSet) -> tuple[PlanJson, ...]:
        """The solver's best valid decisions for this scene (``choices`` mode), as the JSON the
        model is shown and copies."""
        solved = AspPlanner(self.verifier.rules, self.verifier).enumerate(facts, self.options.choices)
        return tuple(s.plan.to_json() for s in solved)

    def _fix_hint(self, facts: FactSet) -> Any:
        """A repair line with the nearest valid plan (asp/fix.lp), for ``repair_fix``."""
        diag = Diagnoser(self.verifier.rules, self.ontology)

        def hint(plan: Any) -> str | None:
            try:
                fix = diag.nearest_fix(facts, plan)
            except AgrilogicError:
                return None  # a schema-invalid candidate: the violations say why
            return "nearest valid plan: " + json.dumps(fix["fix"], separators=(",", ":"))

        return hint

    def plan(self, facts: FactSet) -> PlannerResult:
        """One decision as a :class:`PlannerResult` (``plan`` is None on a planning failure).

        The result's JSON carries ``hallucination``, ``failure`` and ``attempts`` next to
        ``plan``/``verification``; with ``log_path`` set it is also appended as a JSON line.
        """
        outcome = self.decide(facts)
        accepted = outcome.verification.plan if outcome.plan is not None and outcome.verification else None
        result = PlannerResult(
            planner=self.name, plan=accepted, verification=outcome.verification, failure=outcome.failure,
            extras=LanguageModelExtras(outcome.attempts, outcome.hallucination, outcome.repairs, self.config()),
            written=outcome.plan if accepted is not None else None,
        )
        if self.options.log_path:
            self._log(facts, result)
        return result

    def config(self) -> dict[str, Any]:
        """The settings of this planner as recorded in its JSON output (``llm``)."""
        config = asdict(self.options)
        config.pop("log_path")
        config["backend"] = getattr(self.backend, "name", type(self.backend).__name__)
        model = getattr(self.backend, "model_path", None)
        config["model"] = str(model) if model else config.pop("model_path")
        config.pop("model_path", None)
        return config

    def _log(self, facts: FactSet, result: PlannerResult) -> None:
        path = Path(str(self.options.log_path))
        record = {"scene_id": facts.scene_id, **result.to_json()}
        try:
            with path.open("a", encoding="utf-8") as out:
                out.write(json.dumps(record, separators=(",", ":")) + "\n")
        except OSError as exc:
            raise InputError(str(path), f"cannot append to the log ({exc.strerror})") from exc


def _menu_text(menu: tuple[PlanJson, ...]) -> str:
    """The menu as prompt lines (``choices`` mode): the model copies one of them."""
    if not menu:
        return ""
    lines = ["valid decisions (answer with exactly one of these lines):"]
    lines += [choice_text(plan) for plan in menu]
    return "\n".join(lines) + "\n"
