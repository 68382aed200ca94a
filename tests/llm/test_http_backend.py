"""HttpBackend: the HTTP client's fault mapping (stdlib stub server), and the real llama.cpp server
(``python -m llama_cpp.server`` on loopback, started and stopped here)."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

import pytest

from agrilogic.planners.llm.backend import BackendFault, BackendTimeout, BackendUnavailable, GenerationRequest
from agrilogic.planners.llm.embedded import embedded_model_path
from agrilogic.planners.llm.http_backend import HttpBackend
from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner

REPLY = {"choices": [{"message": {"role": "assistant", "content": '{"a": 1}'},
                      "finish_reason": "stop"}],
         "usage": {"prompt_tokens": 12, "completion_tokens": 5}}


class Stub(BaseHTTPRequestHandler):
    bodies: list[dict[str, Any]] = []

    def log_message(self, *args: Any) -> None:
        pass

    def do_POST(self) -> None:
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        Stub.bodies.append(body)
        mode = self.path.split("/")[1]
        if mode == "slow":
            time.sleep(1.0)
        if mode == "err":
            self.send_response(500)
            self.end_headers()
            self.wfile.write(b"model crashed\n  badly")
            return
        payload = b"<html>not json</html>" if mode == "garbage" else json.dumps(REPLY).encode()
        try:
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.end_headers()
            self.wfile.write(payload)
        except BrokenPipeError:  # the client gave up (the timeout case)
            pass


@pytest.fixture(scope="module")
def stub() -> Iterator[str]:
    server = ThreadingHTTPServer(("127.0.0.1", 0), Stub)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_http_ok_and_request_body(stub: str) -> None:
    backend = HttpBackend(stub + "/ok/v1/", model="m")
    gen = backend.generate(GenerationRequest("hi", grammar="root ::= \"x\"", max_tokens=9, seed=3))
    assert (gen.text, gen.finish_reason, gen.tokens_in, gen.tokens_out) == ('{"a": 1}', "stop", 12, 5)
    body = Stub.bodies[-1]
    assert body["messages"] == [{"role": "user", "content": "hi"}]
    assert (body["model"], body["max_tokens"], body["seed"], body["grammar"]) == ("m", 9, 3,
                                                                                  'root ::= "x"')
    backend.generate(GenerationRequest("hi"))
    assert "grammar" not in Stub.bodies[-1]


def test_http_faults_are_typed_one_liners(stub: str) -> None:
    with pytest.raises(BackendFault, match="HTTP 500") as err:
        HttpBackend(stub + "/err/v1").generate(GenerationRequest("hi"))
    assert "\n" not in err.value.one_line() and "model crashed badly" in str(err.value)
    with pytest.raises(BackendFault, match="malformed completion response"):
        HttpBackend(stub + "/garbage/v1").generate(GenerationRequest("hi"))
    with pytest.raises(BackendTimeout, match="within 0.2 s"):
        HttpBackend(stub + "/slow/v1", timeout_s=0.2).generate(GenerationRequest("hi"))
    with pytest.raises(BackendUnavailable, match="cannot connect"):
        HttpBackend(f"http://127.0.0.1:{free_port()}/v1").generate(GenerationRequest("hi"))
    with pytest.raises(BackendUnavailable, match="must start with http"):
        HttpBackend("127.0.0.1:8080/v1")


def test_http_faults_end_in_a_clean_planning_failure(stub: str, fig4_facts: Any) -> None:
    planner = LLMPlanner(LLMOptions(url=stub + "/err/v1", max_repairs=1))
    out = planner.plan(fig4_facts).to_json()
    assert out["plan"] is None and out["verification"] is None
    assert len(out["attempts"]) == 2 and "HTTP 500" in out["failure"]["reason"]
    assert all(a["parse_error"].startswith("backend: ") for a in out["attempts"])


@pytest.fixture(scope="module")
def llama_server(llama_available: None) -> Iterator[str]:
    """A real ``python -m llama_cpp.server`` with the embedded model on a free loopback port."""
    port = free_port()
    log = Path(__file__).parent / f".llama_server_{port}.log"
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [sys.executable, "-m", "llama_cpp.server", "--model", str(embedded_model_path()),
             "--host", "127.0.0.1", "--port", str(port), "--n_ctx", "2048", "--n_threads", "1"],
            stdout=out, stderr=subprocess.STDOUT,
        )
    url = f"http://127.0.0.1:{port}/v1"
    try:
        deadline = time.monotonic() + 90
        while True:
            if proc.poll() is not None:
                pytest.fail(f"llama_cpp.server exited: {log.read_text()[-800:]}")
            try:
                with urllib.request.urlopen(url + "/models", timeout=2):
                    break
            except OSError:
                if time.monotonic() > deadline:
                    pytest.fail("llama_cpp.server did not come up within 90 s")
                time.sleep(0.5)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.unlink(missing_ok=True)


def test_real_llama_server_facts_mode(llama_server: str, fig4_facts: Any, tmp_path: Path) -> None:
    log = tmp_path / "decisions.jsonl"
    planner = LLMPlanner(LLMOptions(url=llama_server, decoding="facts", max_repairs=1,
                                    max_tokens=100, log_path=str(log), timeout_s=90))
    out = planner.plan(fig4_facts).to_json()
    assert (out["plan"] is not None and out["verification"]["valid"]) or (
        out["plan"] is None and "\n" not in out["failure"]["reason"])
    assert 1 <= len(out["attempts"]) <= 2
    for attempt in out["attempts"]:
        assert attempt["tokens_in"] > 0 and attempt["tokens_out"] > 0
        # The server applied the grammar: the text is one JSON value, or was cut at max_tokens.
        if "parse_error" in attempt:
            assert attempt["parse_error"].startswith("output over the length bound"), attempt
        else:
            assert json.loads(attempt["raw"]) == attempt["plan"]
    assert json.loads(log.read_text().splitlines()[-1])["attempts"] == out["attempts"]
