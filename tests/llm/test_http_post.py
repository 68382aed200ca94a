"""The HTTP transport against a real, hostile loopback server: a whole-request deadline, a
response-size cap, and a typed one-line error for every way a server can misbehave."""

from __future__ import annotations

import time

import pytest

from agrilogic.planners.llm.backend import GenerationRequest
from agrilogic.planners.llm.http_backend import HttpBackend
from agrilogic.planners.llm.http_post import BackendFault, BackendTimeout, post

HEADERS = {"Content-Type": "application/json"}


def url(base: str, mode: str) -> str:
    return f"{base}/{mode}/v1/chat/completions"


@pytest.mark.parametrize("mode", ["trickle", "trickle-headers"])
def test_a_trickling_server_cannot_hold_a_request_past_the_deadline(hostile: str, mode: str) -> None:
    # One byte every 0.1 s: each socket read succeeds, so a per-read timeout never fires.
    start = time.perf_counter()
    with pytest.raises(BackendTimeout, match="no complete answer within 0.6 s"):
        post(url(hostile, mode), b"{}", HEADERS, 0.6, 2**20)
    assert time.perf_counter() - start < 2.0


def test_a_server_closing_mid_body_is_a_fault(hostile: str) -> None:
    with pytest.raises(BackendFault, match="closed the connection mid-response") as err:
        post(url(hostile, "midbody"), b"{}", HEADERS, 5.0, 2**20)
    assert "100 bytes read" in str(err.value) and "\n" not in err.value.one_line()


def test_a_declared_huge_body_is_refused_before_reading(hostile: str) -> None:
    start = time.perf_counter()
    with pytest.raises(BackendFault, match="over the 1048576-byte cap"):
        post(url(hostile, "huge"), b"{}", HEADERS, 5.0, 2**20)
    assert time.perf_counter() - start < 2.0


def test_an_endless_body_is_cut_at_the_cap(hostile: str) -> None:
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(BackendFault, match="over the 1048576-byte cap"):
            post(url(hostile, "endless"), b"{}", HEADERS, 10.0, 2**20)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 8 * 2**20  # the cap plus one chunk, not what the server would send


def test_the_backend_defaults_cap_the_body(hostile: str) -> None:
    backend = HttpBackend(f"{hostile}/huge/v1")
    assert backend.max_response_bytes == 8 * 2**20
    with pytest.raises(BackendFault, match="over the 8388608-byte cap"):
        backend.generate(GenerationRequest("hi"))


@pytest.mark.parametrize(("name", "problem"), [
    ("deep.txt", "nested deeper than 32 levels"),
    ("nan_target.txt", "NaN is not a JSON number"),
    ("huge_id.txt", "a number has more than 4300 digits"),
])
def test_a_broken_envelope_is_a_malformed_response(hostile: str, name: str, problem: str) -> None:
    with pytest.raises(BackendFault, match="malformed completion response") as err:
        HttpBackend(f"{hostile}/envelope/{name}/v1").generate(GenerationRequest("hi"))
    assert problem in str(err.value) and "\n" not in err.value.one_line()


def test_a_non_string_content_is_a_malformed_response(hostile: str) -> None:
    with pytest.raises(BackendFault, match="content is a dict, not a string"):
        HttpBackend(f"{hostile}/envelope/envelope_content_not_string.json/v1").generate(GenerationRequest("hi"))
