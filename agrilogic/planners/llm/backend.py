"""Text-generation backends: the contract every backend meets, and the faults it may raise.

A backend takes a :class:`GenerationRequest` (one user message, an optional GBNF grammar, sampling
settings) and returns a :class:`Generation`, or raises a :class:`BackendError` subclass with a
one-line message: :class:`BackendUnavailable` (not installed, model missing, server down),
:class:`BackendTimeout` (over ``timeout_s``), :class:`BackendFault` (the backend failed while
generating, an HTTP error status, a malformed response).  The repair loop records each of these
as a failed attempt; none of them ever yields a partial plan.

The backends themselves: :class:`~agrilogic.planners.llm.llama_backend.LlamaCppBackend`
(llama.cpp in-process, the embedded Gemma 3 270M by default) and
:class:`~agrilogic.planners.llm.http_backend.HttpBackend` (any OpenAI-compatible server).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from agrilogic.errors import BackendError as BackendError
from agrilogic.planners.llm.http_post import BackendFault as BackendFault
from agrilogic.planners.llm.http_post import BackendTimeout as BackendTimeout
from agrilogic.planners.llm.http_post import BackendUnavailable as BackendUnavailable

#: Sampling beyond temperature/top-p, fixed for every backend: llama.cpp's default top-k (it
#: also keeps top-p from sorting a 262k-token vocabulary), no min-p, no repetition penalty
#: (JSON repeats its keys on purpose).
TOP_K = 40


@dataclass(frozen=True)
class GenerationRequest:
    """One generation.

    Attributes:
        prompt: the user message (the rendered prompt template).
        grammar: GBNF text constraining the output, or None for free decoding.
        max_tokens: bound on generated tokens; hitting it gives ``finish_reason == "length"``.
        temperature, top_p: sampling settings (the paper: 0.2, 0.9).
        seed: sampling seed, fixed for reproducibility.
        choices: the grammar's whole language when it is a finite list of texts (``choices``
            mode). The in-process backend then enforces it with a token mask instead of the
            grammar (menu_mask.py), and stops as soon as the text so far is a prefix of
            exactly one entry, returning that entry: nothing else can follow, so the text is
            the one sampling to the end would give (``Generation.completed``). The HTTP
            backend sends the grammar.
    """

    prompt: str
    grammar: str | None = None
    max_tokens: int = 256
    temperature: float = 0.2
    top_p: float = 0.9
    seed: int = 0
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class Generation:
    """What a backend produced.

    Attributes:
        text: the generated text (no prompt).
        finish_reason: ``stop`` (end of turn / grammar complete) or ``length`` (hit max_tokens).
        tokens_in: prompt tokens, as the backend counted them.
        tokens_out: generated (sampled) tokens.
        generation_s: wall time of the call [s].
        completed: characters appended from the one choice left (see
            ``GenerationRequest.choices``); 0 when every character was sampled.
    """

    text: str
    finish_reason: str
    tokens_in: int
    tokens_out: int
    generation_s: float
    completed: int = 0


class Backend(Protocol):
    """Anything that turns a :class:`GenerationRequest` into a :class:`Generation`."""

    name: str

    def generate(self, request: GenerationRequest) -> Generation:
        """Generate once; raise :class:`BackendError` on any fault."""
        ...
