"""Shared fixtures of the language-model planner tests."""

from __future__ import annotations

import contextlib
import importlib.util
import json
import threading
import time
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

from agrilogic.facts import FactSet, build_facts
from agrilogic.scene import load_scene
from agrilogic.verify import Verifier

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
HAVE_LLAMA = importlib.util.find_spec("llama_cpp") is not None
SKIP_REASON = "llama-cpp-python is not installed (pip install 'agrilogic[llm]'; see docs/llm.md)"


@pytest.fixture(scope="session")
def fig4_facts() -> FactSet:
    return build_facts(load_scene(EXAMPLES / "fig4_leaf_occlusion.json"))


@pytest.fixture(scope="session")
def fig4_plan() -> dict[str, Any]:
    return json.loads((EXAMPLES / "fig4_leaf_occlusion.plan.json").read_text())


@pytest.fixture(scope="session")
def verifier() -> Verifier:
    return Verifier()


@pytest.fixture(scope="session")
def llama_available() -> None:
    """Skip the test (with the reason) when llama-cpp-python cannot be imported."""
    if not HAVE_LLAMA:
        pytest.skip(SKIP_REASON)


@pytest.fixture(scope="session")
def embedded_backend() -> Any:
    """The real embedded Gemma 3 270M, loaded once for the whole session."""
    if not HAVE_LLAMA:
        pytest.skip(SKIP_REASON)
    from agrilogic.planners.llm.llama_backend import LlamaCppBackend

    return LlamaCppBackend(timeout_s=120)


# ---------------------------------------------------------------------------
# A hostile OpenAI-compatible server (real http.server on loopback, in a thread)
# ---------------------------------------------------------------------------
BROKEN_LLM = Path(__file__).resolve().parents[1] / "fixtures" / "broken" / "llm"


def completion(content: Any) -> bytes:
    """A chat-completion envelope around ``content`` (any JSON value; normally a string)."""
    return json.dumps({"choices": [{"message": {"role": "assistant", "content": content},
                                    "finish_reason": "stop"}],
                       "usage": {"prompt_tokens": 10, "completion_tokens": 5}}).encode()


class Hostile(BaseHTTPRequestHandler):
    """``POST /MODE[/ARG]/v1/chat/completions``; MODE picks the misbehaviour:

    ``content/NAME``: a well-formed envelope whose content is tests/fixtures/broken/llm/NAME;
    ``trickle``: honest headers, then one body byte every 0.1 s; ``trickle-headers``: the status
    line itself one byte every 0.1 s; ``midbody``: Content-Length 10000, 100 bytes, close;
    ``huge``: a 400 MB Content-Length; ``endless``: no length, 64 KiB chunks until the client
    goes; ``envelope/NAME``: the file itself as the whole response body; ``big/N``: a plan whose
    one evidence token is N characters; ``status``: HTTP 503 with ESC and BEL in its reason
    phrase and body.
    """

    protocol_version = "HTTP/1.1"

    def log_message(self, *args: Any) -> None:
        pass

    def _head(self, length: int | None) -> None:
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        if length is not None:
            self.send_header("Content-Length", str(length))
        else:
            self.send_header("Connection", "close")
        self.end_headers()

    def handle(self) -> None:
        # The client hangs up first, as it should; without this socketserver prints a traceback.
        with contextlib.suppress(BrokenPipeError, ConnectionResetError):
            super().handle()

    def do_POST(self) -> None:
        self.close_connection = True  # one request per connection: no keep-alive read after a hang-up
        self.rfile.read(int(self.headers["Content-Length"]))
        mode, _, arg = self.path.strip("/").partition("/")
        arg = arg.split("/v1")[0]
        try:
            if mode == "content":
                body = completion((BROKEN_LLM / arg).read_text())
                self._head(len(body))
                self.wfile.write(body)
            elif mode == "big":  # a plan whose one evidence token is ARG characters long
                plan = {"task": "harvest", "target_id": 1, "cooperation": False,
                        "actions": [{"primitive": "approach", "arm": "primary", "object_id": 1}],
                        "evidence": {"attributes": [[1, "x" * int(arg)]], "relations": []}}
                body = completion(json.dumps(plan))
                self._head(len(body))
                self.wfile.write(body)
            elif mode == "status":  # an HTTP error whose reason phrase and body carry ESC and BEL
                body = b"\x1b[2J\x1b]0;owned\x07 server says \x1b[31mno\x07"
                self.send_response(503, "Busy\x1b[2J\x07")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)
            elif mode == "envelope":
                body = (BROKEN_LLM / arg).read_bytes()
                self._head(len(body))
                self.wfile.write(body)
            elif mode == "trickle":
                body = completion('{"task": "idle"}')
                self._head(len(body))
                for k in range(len(body)):
                    self.wfile.write(body[k:k + 1])
                    self.wfile.flush()
                    time.sleep(0.1)
            elif mode == "trickle-headers":
                for ch in b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\n":
                    self.wfile.write(bytes([ch]))
                    self.wfile.flush()
                    time.sleep(0.1)
            elif mode == "midbody":
                self._head(10000)
                self.wfile.write(completion("x")[:100])
                self.wfile.flush()
                self.close_connection = True
            elif mode == "huge":
                self._head(400 * 2**20)
                self.wfile.write(b'{"choices": [')
            elif mode == "endless":
                self._head(None)
                chunk = b" " * 65536
                while True:
                    self.wfile.write(chunk)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the client gave up, as it should


@pytest.fixture(scope="session")
def hostile() -> Iterator[str]:
    """Base URL of the hostile server: ``f"{hostile}/MODE/ARG/v1"`` is an --llm-url."""
    server = ThreadingHTTPServer(("127.0.0.1", 0), Hostile)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()
