"""LlamaCppBackend: the JSON-end stop, and the real embedded model (grammar checks, flash attention)."""

from __future__ import annotations

from typing import Any

import pytest

from agrilogic.planners.llm.backend import BackendFault
from agrilogic.planners.llm.llama_backend import LlamaCppBackend, json_complete


@pytest.mark.parametrize(("text", "done"), [
    ("", False), ("  ", False), ('{"a": [1, {"b": "}"}', False), ('{"a": [1, {"b": "}"}]}', True),
    ('{"a": "\\"}"', False), ("```json\n{\"a\": 1}", True), ("```json", False),
    ("Sure, here", True), ('{"a": [1}', True), ("[1, 2]", True),
])
def test_json_complete(text: str, done: bool) -> None:
    assert json_complete(text) is done


@pytest.mark.parametrize("bad", ["root ::= (", "root ::= undefined-rule"])
def test_llama_cpp_rejects_bad_grammar_before_sampling(embedded_backend: Any, bad: str) -> None:
    with pytest.raises(BackendFault, match="llama.cpp rejected the grammar"):
        embedded_backend.grammar(bad)


def test_flash_attention_is_on_by_default_and_can_be_turned_off(embedded_backend: Any) -> None:
    import llama_cpp

    assert embedded_backend.llm.context_params.flash_attn_type == llama_cpp.LLAMA_FLASH_ATTN_TYPE_ENABLED
    plain = LlamaCppBackend(n_ctx=256, flash_attn=False)
    assert plain.llm.context_params.flash_attn_type == llama_cpp.LLAMA_FLASH_ATTN_TYPE_DISABLED
