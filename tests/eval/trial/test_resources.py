"""agrilogic.eval.trial.resources: the per-process model cache and the per-module latency and memory meter."""

from __future__ import annotations

import time

import pytest

from agrilogic.eval.trial import resources as tr


def test_modules_accumulate_latency_calls_and_memory() -> None:
    m = tr.Modules()
    m.add("plan", 0.25)
    m.add("plan", 0.5, calls=2)
    m.add("render", -1.0)  # a clock that went backwards counts as nothing
    assert m.modules["plan"]["latency_s"] == 0.75 and m.modules["plan"]["calls"] == 3
    assert m.modules["render"]["latency_s"] == 0.0
    assert m.modules["plan"]["peak_memory_bytes"] > 1_000_000  # this process holds megabytes
    with m.timed("verify"):
        time.sleep(0.01)
    assert m.modules["verify"]["latency_s"] >= 0.01 and m.modules["verify"]["calls"] == 1


def test_modules_copy_is_independent() -> None:
    m = tr.Modules()
    m.add("plan", 1.0)
    c = m.copy()
    c.add("plan", 1.0)
    assert m.modules["plan"]["latency_s"] == 1.0 and c.modules["plan"]["latency_s"] == 2.0


def test_cache_makes_each_resource_once_per_key(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tr, "MODEL_CACHE", {})
    made: list[str] = []
    for key in ("a", "a", "b"):
        tr._cached(key, lambda k=key: made.append(k) or k)
    assert made == ["a", "b"]
    tr.clear_caches()
    tr._cached("a", lambda: made.append("a again"))
    assert made[-1] == "a again"
