"""``--decoding choices`` (the solver as the model's menu) and the opt-in nearest-fix repair hint."""

from __future__ import annotations

import json
import re
from typing import Any

import pytest

from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.llm.backend import Generation, GenerationRequest
from agrilogic.planners.llm.gbnf import GrammarError
from agrilogic.planners.llm.grammar import build_grammar, choice_text, choices_grammar
from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner
from agrilogic.schemas import plan_schema


class ScriptedBackend:
    name = "scripted"

    def __init__(self, *texts: str) -> None:
        self.texts = list(texts)
        self.requests: list[GenerationRequest] = []

    def generate(self, request: GenerationRequest) -> Generation:
        self.requests.append(request)
        return Generation(self.texts.pop(0), "stop", 100, 20, 0.05)


def _language(grammar_text: str) -> set[str]:
    """The finite language of a choices grammar: every quoted alternative, unescaped."""
    return {json.loads(m) for m in re.findall(r'::= ("(?:[^"\\]|\\.)*")', grammar_text)}


def test_choices_grammar_admits_exactly_the_menu(fig4_facts: Any, verifier: Any) -> None:
    menu = [s.plan.to_json() for s in AspPlanner(verifier.rules, verifier).enumerate(fig4_facts, 4)]
    assert menu, "the solver offers at least one valid decision"
    grammar = choices_grammar(menu)
    assert _language(grammar.text) == {choice_text(p) for p in menu}
    assert grammar.text.startswith("root ::= " + " | ".join(f"choice{k}" for k in range(len(menu))))
    assert build_grammar("choices", plan_schema(), choices=menu) == grammar
    for text in _language(grammar.text):  # every admitted text is a verified plan
        assert verifier.check(fig4_facts, json.loads(text)).valid


def test_empty_menu_is_a_grammar_error() -> None:
    with pytest.raises(GrammarError):
        choices_grammar([])


def test_planner_offers_the_solver_menu_in_grammar_and_prompt(fig4_facts: Any, verifier: Any) -> None:
    menu = [s.plan.to_json() for s in AspPlanner(verifier.rules, verifier).enumerate(fig4_facts, 3)]
    backend = ScriptedBackend(choice_text(menu[-1]))
    planner = LLMPlanner(LLMOptions(decoding="choices", choices=3), backend=backend, verifier=verifier)
    result = planner.plan(fig4_facts)
    assert result.accepted and result.plan_json == menu[-1]
    request = backend.requests[0]
    assert request.grammar is not None and _language(request.grammar) == {choice_text(p) for p in menu}
    assert set(request.choices) == {choice_text(p) for p in menu}  # the language, for an early stop
    for plan in menu:
        assert choice_text(plan) in request.prompt


def test_choices_option_is_checked() -> None:
    with pytest.raises(Exception, match="--choices"):
        LLMOptions(decoding="choices", choices=0)


def test_repair_fix_adds_the_nearest_valid_plan_only_when_asked(fig4_facts: Any, verifier: Any,
                                                                fig4_plan: dict[str, Any]) -> None:
    wrong = dict(fig4_plan, actions=list(reversed(fig4_plan["actions"])))
    for repair_fix in (False, True):
        backend = ScriptedBackend(json.dumps(wrong), json.dumps(fig4_plan))
        planner = LLMPlanner(LLMOptions(repair_fix=repair_fix, max_repairs=1), backend=backend,
                             verifier=verifier)
        assert planner.plan(fig4_facts).accepted
        repair_prompt = backend.requests[1].prompt
        assert ("nearest valid plan:" in repair_prompt) is repair_fix


def test_menu_decoding_on_the_real_model_returns_a_menu_entry(
        embedded_backend: Any, fig4_facts: Any, verifier: Any) -> None:
    """A real llama.cpp run with the token mask and the early stop: an entry, fewer tokens sampled."""
    menu = [s.plan.to_json() for s in AspPlanner(verifier.rules, verifier).enumerate(fig4_facts, 4)]
    texts = tuple(choice_text(p) for p in menu)
    grammar = choices_grammar(menu).text
    prompt = "Pick one decision:\n" + "\n".join(texts) + "\nAnswer: "
    for seed in (0, 1, 2):
        gen = embedded_backend.generate(GenerationRequest(prompt, grammar, max_tokens=400, temperature=0.8,
                                                          seed=seed, choices=texts))
        assert gen.text in texts and gen.finish_reason == "stop"
        n_tokens = len(embedded_backend.llm.tokenize(gen.text.encode(), add_bos=False, special=False))
        assert gen.completed > 0 and gen.tokens_out < n_tokens
    full = embedded_backend.generate(GenerationRequest(prompt, grammar, max_tokens=400, temperature=0.0))
    assert full.text in texts and full.completed == 0  # the grammar path (no menu given) still works
