"""llama.cpp in-process (llama-cpp-python): the embedded Gemma 3 270M or any GGUF file.

``llama_cpp`` is the ``llm`` extra: it is imported when a :class:`LlamaCppBackend` is built, so the
rest of the planner (and ``--llm-url``) works without it. The embedded model's file is
:mod:`.embedded`'s (assembled atomically on first use).
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

from agrilogic.planners.llm.backend import (
    TOP_K,
    BackendFault,
    BackendTimeout,
    BackendUnavailable,
    Generation,
    GenerationRequest,
)
from agrilogic.planners.llm.embedded import embedded_model_path
from agrilogic.planners.llm.menu_mask import MenuMask
from agrilogic.planners.llm.native_log import quiet_native_stderr
from agrilogic.planners.llm_options import DEFAULT_TIMEOUT_S


def json_complete(text: str) -> bool:
    """True once ``text`` can no longer become more of one JSON object or array.

    That is: a top-level ``{...}``/``[...]`` has closed (strings and escapes respected), a
    bracket closed the wrong opener, or the first non-blank character (after an optional
    Markdown fence line) cannot start one.  Used only to end a free generation early; whether
    the text is a plan is decided elsewhere.
    """
    body = text.lstrip()
    if body.startswith("```"):
        if "\n" not in body:
            return False
        body = body.split("\n", 1)[1].lstrip()
    if not body:
        return False
    if body[0] not in "{[":
        return True
    openers: list[str] = []
    in_string = escaped = False
    for ch in body:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "{[":
            openers.append(ch)
        elif ch in "}]":
            if not openers or openers.pop() != ("{" if ch == "}" else "["):
                return True
            if not openers:
                return True
    return False


class _Stop:
    """llama-cpp-python stopping criterion: the deadline, then the end of the JSON value, or
    (with a finite list of choices) the moment only one choice is still possible."""

    def __init__(self, llm: Any, n_prompt: int, deadline: float, choices: tuple[str, ...] = ()) -> None:
        self.llm = llm
        self.n_prompt = n_prompt
        self.deadline = deadline
        self.choices = choices
        self.timed_out = False
        self.only: str | None = None

    def __call__(self, input_ids: Any, _logits: Any) -> bool:
        if time.perf_counter() > self.deadline:
            self.timed_out = True
            return True
        generated = [int(t) for t in input_ids[self.n_prompt:]]
        if not generated:
            return False
        text = self.llm.detokenize(generated).decode("utf-8", errors="ignore")
        if self.choices:
            left = [c for c in self.choices if c.startswith(text)]
            if len(left) == 1:
                self.only = left[0]
                return True
        return json_complete(text)


class LlamaCppBackend:
    """llama.cpp in-process through llama-cpp-python.

    The model's own chat template (GGUF ``tokenizer.chat_template``) wraps the prompt when it has
    one; otherwise the prompt is used as is.  Consecutive requests that share a prefix (all the
    attempts of one decision) reuse llama.cpp's KV cache for that prefix.  Generation ends at
    end of turn, when a grammar completes, ``max_tokens``, the timeout, or as soon as the text
    has closed one JSON value (or begun with something that cannot be one, see
    :func:`json_complete`): a base model would otherwise run on to ``max_tokens``.

    Args:
        model_path: a GGUF file; None = the embedded Gemma 3 270M.
        n_ctx: context window [tokens].
        n_threads: CPU threads (default: half the cores, at least 1 — llama-cpp-python's own
            default; ggml's threads spin-wait, so more threads than free cores is much slower).
        timeout_s: per-generation wall-clock limit [s], checked after every token.
        flash_attn: llama.cpp's fused attention kernel (on by default: 19 % faster on a
            1,300-token prompt on one core, same greedy output; see BENCHMARKS.md).
        verbose: let llama.cpp's own log lines through to stderr (``--verbose``); by default
            they are captured while the model loads (:mod:`.native_log`) and kept in
            ``native_log``.
    """

    name = "llama.cpp"

    def __init__(
        self,
        model_path: str | Path | None = None,
        *,
        n_ctx: int = 2048,
        n_threads: int | None = None,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        flash_attn: bool = True,
        verbose: bool = False,
    ) -> None:
        try:
            import llama_cpp  # the llm extra, imported only when this backend is built
        except ImportError as exc:
            raise BackendUnavailable(
                "llama-cpp-python is not installed (see docs/llm.md for the build command)"
            ) from exc
        path = Path(model_path) if model_path else embedded_model_path()
        if not path.is_file():
            raise BackendUnavailable(f"{path}: model file not found")
        threads = n_threads or max((os.cpu_count() or 2) // 2, 1)
        with quiet_native_stderr(not verbose) as native:
            try:
                self.llm = llama_cpp.Llama(
                    model_path=str(path), n_ctx=n_ctx, n_threads=threads, n_threads_batch=threads,
                    flash_attn=flash_attn, verbose=verbose,
                )
            except (ValueError, RuntimeError, OSError) as exc:
                failure: BaseException | None = exc
            else:
                failure = None
        self.native_log = native.text
        if failure is not None:
            said = f"; llama.cpp: {native.last()}" if native.last() else ""
            raise BackendUnavailable(f"{path}: cannot load model ({failure}{said})") from failure
        self._lib = llama_cpp
        self.model_path = path
        self.timeout_s = timeout_s
        self.template = self.llm.metadata.get("tokenizer.chat_template")
        self._formatter: Any = None
        if self.template:
            from llama_cpp.llama_chat_format import Jinja2ChatFormatter  # the llm extra

            model = self.llm._model
            eos, bos = self.llm.token_eos(), self.llm.token_bos()
            self._bos_text = model.token_get_text(bos) if bos != -1 else ""
            self._formatter = Jinja2ChatFormatter(
                template=self.template, eos_token=model.token_get_text(eos) if eos != -1 else "",
                bos_token=self._bos_text, stop_token_ids=[eos],
            )
        self._grammars: dict[str, Any] = {}

    def prompt_tokens(self, prompt: str) -> list[int]:
        """The exact token sequence sent for ``prompt`` (chat template applied, one BOS)."""
        text = prompt
        if self._formatter is not None:
            text = self._formatter(messages=[{"role": "user", "content": prompt}]).prompt
            if self._bos_text and text.startswith(self._bos_text):
                text = text[len(self._bos_text):]
        return list(self.llm.tokenize(text.encode("utf-8"), add_bos=True, special=True))

    def grammar(self, text: str) -> Any:
        """A checked ``LlamaGrammar``: llama.cpp's own parser must accept ``text``.

        Raises:
            BackendFault: llama.cpp rejects the grammar (passing it on would crash the sampler).
        """
        if text not in self._grammars:
            lib = self._lib
            sampler = lib.llama_sampler_init_grammar(
                self.llm._model.vocab, text.encode("utf-8"), b"root"
            )
            if not sampler:
                first = text.strip().splitlines()[0][:80] if text.strip() else "(empty)"
                raise BackendFault(f"llama.cpp rejected the grammar (starts: {first})")
            lib.llama_sampler_free(sampler)
            self._grammars[text] = lib.LlamaGrammar.from_string(text, verbose=False)
        return self._grammars[text]

    def generate(self, request: GenerationRequest) -> Generation:
        """Generate with llama.cpp; see :class:`~agrilogic.planners.llm.backend.Backend`."""
        start = time.perf_counter()
        tokens = self.prompt_tokens(request.prompt)
        grammar = processors = None
        if request.choices:  # a finite menu: a token mask enforces it (menu_mask.py)
            mask = MenuMask([self.llm.tokenize(c.encode("utf-8"), add_bos=False, special=False)
                             for c in request.choices], len(tokens))
            processors = self._lib.LogitsProcessorList([mask])
        elif request.grammar:
            grammar = self.grammar(request.grammar)
        stop = _Stop(self.llm, len(tokens), start + self.timeout_s, request.choices)
        try:
            out: Any = self.llm.create_completion(
                tokens, max_tokens=request.max_tokens, temperature=request.temperature,
                top_p=request.top_p, top_k=TOP_K, min_p=0.0, repeat_penalty=1.0,
                seed=request.seed, grammar=grammar, logits_processor=processors,
                stopping_criteria=self._lib.StoppingCriteriaList([stop]),
            )
        except (ValueError, RuntimeError, OSError) as exc:
            raise BackendFault(f"llama.cpp failed: {exc}") from exc
        elapsed = time.perf_counter() - start
        if stop.timed_out:
            raise BackendTimeout(f"llama.cpp generation exceeded {self.timeout_s:g} s")
        choice = out["choices"][0]
        usage = out.get("usage") or {}
        text = choice.get("text") or ""
        completed = 0
        if stop.only is not None and stop.only.startswith(text):
            completed = len(stop.only) - len(text)
            text = stop.only
        return Generation(
            text=text,
            finish_reason="stop" if completed else str(choice.get("finish_reason") or "stop"),
            tokens_in=int(usage.get("prompt_tokens", len(tokens))),
            tokens_out=int(usage.get("completion_tokens", 0)),
            generation_s=elapsed,
            completed=completed,
        )
