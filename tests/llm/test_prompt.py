"""The editable prompt template: sections, placeholders, repair feedback, cache-friendly prefix."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.planners.llm.prompt import (
    Feedback,
    PromptTemplate,
    default_prompt_path,
    id_ranges,
    prompt_context,
)
from agrilogic.schemas import plan_schema


@pytest.fixture
def context(fig4_facts: Any) -> dict[str, str]:
    onto = Ontology.load()
    return prompt_context(onto, fig4_facts.to_text(), fig4_facts.object_ids, plan_schema(onto))


def test_packaged_template_renders_facts_and_vocabulary(context: dict[str, str],
                                                        fig4_facts: Any) -> None:
    assert default_prompt_path().is_file()
    prompt = PromptTemplate.load().render(context)
    assert fig4_facts.to_text().strip() in prompt
    assert "harvest|prune|thin|idle" in prompt and "occluded|attached_to" in prompt
    assert "$" not in prompt and "Rejected" not in prompt
    assert not any(line.startswith("#") for line in prompt.splitlines())
    assert prompt.rstrip().endswith("JSON:")


def test_repair_prompt_extends_the_first_prompt(context: dict[str, str]) -> None:
    template = PromptTemplate.load()
    first = template.render(context)
    repair = template.render(context, Feedback('{"task": "dance"}', ("[schema/x] bad task",)))
    head = first.rstrip().removesuffix("JSON:")
    assert repair.startswith(head)  # same prefix: llama.cpp reuses its KV cache
    assert '{"task": "dance"}' in repair and "- [schema/x] bad task" in repair
    assert "ids only from: 1-5)" in repair[len(head):]
    empty = template.render(context, Feedback("  ", ("empty output",)))
    assert "(empty output)" in empty


def test_custom_template(tmp_path: Path, context: dict[str, str]) -> None:
    path = tmp_path / "p.txt"
    path.write_text("# comment\n[plan]\nF=$facts costs $$5$repair\n[repair]\nR $candidate\n")
    text = PromptTemplate.load(path).render(context, Feedback("x", ()))
    assert text.startswith("F=scene fig4-leaf-occlusion") and "costs $5\nR x" in text


@pytest.mark.parametrize(("text", "words"), [
    ("[plan]\n$facts\n", "missing the [repair] section"),
    ("[plan]\n$fatcs\n[repair]\n", "unknown placeholder(s) $fatcs"),
    ("[plan]\n$facts\n[repair]\n$repair\n", "[repair] uses unknown placeholder(s) $repair"),
    ("hello\n[plan]\n[repair]\n", "text before the first"),
    ("[plan]\n$ 5\n[repair]\n", "malformed"),
])
def test_broken_templates(tmp_path: Path, text: str, words: str) -> None:
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        PromptTemplate.load(path)
    assert words in str(err.value) and str(path) in str(err.value)


def test_missing_template_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read prompt template"):
        PromptTemplate.load(tmp_path / "nope.txt")


@pytest.mark.parametrize(("ids", "text"), [
    ((), ""), ((3,), "3"), ((1, 2), "1,2"), ((1, 2, 3), "1-3"), ((5, 1, 2, 3, 9, 10, 11, 40), "1-3,5,9-11,40"),
    ((2, 2, 1), "1,2"),
])
def test_object_ids_are_written_as_runs(ids: tuple[int, ...], text: str) -> None:
    assert id_ranges(ids) == text
