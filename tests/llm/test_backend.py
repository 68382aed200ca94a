"""agrilogic.planners.llm.backend: the contract every backend meets (request defaults, the
generation record) and the faults it may raise (each a BackendError, so one line and exit 2)."""

from __future__ import annotations

import dataclasses

import pytest

from agrilogic.errors import AgrilogicError, BackendError
from agrilogic.planners.llm.backend import (
    BackendFault,
    BackendTimeout,
    BackendUnavailable,
    Generation,
    GenerationRequest,
)


def test_request_defaults_are_the_paper_s_sampling() -> None:
    request = GenerationRequest("hi")
    assert (request.temperature, request.top_p, request.seed, request.grammar, request.choices) == (
        0.2, 0.9, 0, None, ())
    with pytest.raises(dataclasses.FrozenInstanceError):
        request.prompt = "other"  # type: ignore[misc]
    assert Generation("x", "stop", 1, 1, 0.1).completed == 0


@pytest.mark.parametrize("fault", [BackendFault, BackendTimeout, BackendUnavailable])
def test_every_fault_is_a_one_line_backend_error(fault: type[BackendError]) -> None:
    exc = fault("server\n   said  no")
    assert isinstance(exc, BackendError) and isinstance(exc, AgrilogicError)
    assert exc.one_line() == "server said no" and exc.exit_code == 2
