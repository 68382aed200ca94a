"""Any OpenAI-compatible ``/chat/completions`` server (llama.cpp server, vLLM, Ollama), over HTTP.

The transport (one POST under a whole-request deadline and a size cap) is
:mod:`~agrilogic.planners.llm.http_post`; the reply is parsed by :mod:`.strict_json`.
"""

from __future__ import annotations

import json
import time
from typing import Any

from agrilogic.errors import InputError
from agrilogic.planners.llm import strict_json
from agrilogic.planners.llm.backend import (
    TOP_K,
    BackendFault,
    BackendUnavailable,
    Generation,
    GenerationRequest,
)
from agrilogic.planners.llm.http_post import post
from agrilogic.planners.llm_options import DEFAULT_TIMEOUT_S, MAX_RESPONSE_BYTES, check_url


class HttpBackend:
    """An OpenAI-compatible ``/chat/completions`` endpoint (llama.cpp server, vLLM, Ollama).

    The grammar, when there is one, is sent in the llama.cpp ``grammar`` field; a server that
    ignores that field decodes freely (the verifier still checks every candidate).

    Bounds (each breach is one failed attempt, never a crash): ``timeout_s`` is a deadline on
    the whole request (connect, send, headers, body) — a watchdog shuts the socket down when
    it passes, so a server trickling bytes cannot hold a decision longer; the response body
    is read up to ``max_response_bytes``; the body must be strict JSON of bounded depth
    (:mod:`.strict_json`). A server that closes mid-body, or sends anything else, is a
    :class:`BackendFault`. Proxies (``http_proxy``) are not used.

    Args:
        url: the API base, e.g. ``http://127.0.0.1:8080/v1``.
        model: the ``model`` field of the request.
        timeout_s: whole-request deadline [s].
        api_key: sent as a Bearer token when given.
        max_response_bytes: largest response body read [bytes].
    """

    name = "http"

    def __init__(
        self, url: str, *, model: str = "default", timeout_s: float = DEFAULT_TIMEOUT_S,
        api_key: str | None = None, max_response_bytes: int = MAX_RESPONSE_BYTES,
    ) -> None:
        try:
            check_url(url)
        except InputError as exc:
            raise BackendUnavailable(exc.one_line()) from None
        if not timeout_s > 0:
            raise BackendUnavailable(f"the LLM timeout must be > 0 s, got {timeout_s!r}")
        self.url = url.rstrip("/") + "/chat/completions"
        self.model = model
        self.timeout_s = timeout_s
        self.api_key = api_key
        self.max_response_bytes = max_response_bytes

    def body(self, request: GenerationRequest) -> dict[str, Any]:
        """The JSON request body for ``request``."""
        body: dict[str, Any] = {
            "model": self.model,
            "messages": [{"role": "user", "content": request.prompt}],
            "max_tokens": request.max_tokens, "temperature": request.temperature,
            "top_p": request.top_p, "seed": request.seed, "stream": False,
            "top_k": TOP_K, "min_p": 0.0, "repeat_penalty": 1.0,
        }
        if request.grammar:
            body["grammar"] = request.grammar
        return body

    def generate(self, request: GenerationRequest) -> Generation:
        """POST one chat completion; see :class:`~agrilogic.planners.llm.backend.Backend`."""
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        data = json.dumps(self.body(request)).encode("utf-8")
        start = time.perf_counter()
        payload = post(self.url, data, headers, self.timeout_s, self.max_response_bytes)
        elapsed = time.perf_counter() - start
        try:
            reply = strict_json.loads(payload)
            choice = reply["choices"][0]
            text = choice["message"].get("content") or ""
            if not isinstance(text, str):
                raise TypeError(f"message content is a {type(text).__name__}, not a string")
            usage = reply.get("usage") or {}
            return Generation(
                text=text, finish_reason=str(choice.get("finish_reason") or "stop"),
                tokens_in=_count(usage.get("prompt_tokens", 0)),
                tokens_out=_count(usage.get("completion_tokens", 0)), generation_s=elapsed,
            )
        except (ValueError, KeyError, IndexError, TypeError, AttributeError) as exc:
            raise BackendFault(f"{self.url}: malformed completion response ({_short(exc)})") from exc


def _short(exc: BaseException) -> str:
    text = " ".join(f"{type(exc).__name__}: {exc}".split())
    return text if len(text) <= 200 else text[:200] + " ..."


def _count(value: Any) -> int:
    """A token count from a response: a non-negative integer, else 0 (informational only)."""
    return value if isinstance(value, int) and not isinstance(value, bool) and 0 <= value < 2**31 else 0
