"""Per-process resources of a trial worker: cached robot model, rules, language model and
scene-graph model (loaded once per process), and the per-module latency and memory meter."""

from __future__ import annotations

import dataclasses
import os
import resource
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agrilogic.eval.trial.spec import TrialConfig, resolve_checkpoint
from agrilogic.gates import AdmissionConfig
from agrilogic.planners.llm import LLMOptions, make_backend
from agrilogic.sim.robot_plan import Arms, load_arms
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

if TYPE_CHECKING:
    from torch import nn

# ---------------------------------------------------------------------------------------------
# Per-process caches: robot model, rules, language model, scene-graph model
# ---------------------------------------------------------------------------------------------
MODEL_CACHE: dict[Any, Any] = {}


def _cached(key: Any, make: Callable[[], Any]) -> Any:
    if key not in MODEL_CACHE:
        MODEL_CACHE[key] = make()
    return MODEL_CACHE[key]


def clear_caches() -> None:
    """Forget the loaded models (tests; a worker keeps them for its whole life)."""
    MODEL_CACHE.clear()


def robot_arms(robot: str | None, push_direction: str = "clearing",
               tool_tilts_deg: tuple[float, ...] | None = None) -> Arms:
    """The trial's robot, its gate set up as the campaign says (the reference sheet's
    gate and cart placement screen with the same settings as the planners' plans)."""
    def make() -> Arms:
        arms: Arms = _cached(("arms", robot), lambda: load_arms(robot, 0))  # the model, loaded once
        config = dataclasses.replace(arms.gate.config, push_direction=push_direction)
        if tool_tilts_deg is not None:
            config = dataclasses.replace(config, tool_tilts_deg=tuple(tool_tilts_deg))
        return dataclasses.replace(arms, gate=dataclasses.replace(arms.gate, config=config))

    made: Arms = _cached(("arms", robot, push_direction, tool_tilts_deg), make)
    return made


def rules_and_verifier(cfg: TrialConfig) -> tuple[RuleSet, Verifier]:
    def make() -> tuple[RuleSet, Verifier]:
        rules = RuleSet.load(list(cfg.rules), list(cfg.constants))
        return rules, Verifier(rules)

    made: tuple[RuleSet, Verifier] = _cached(("rules", cfg.rules, cfg.constants), make)
    return made


def llm_backend(options: Mapping[str, Any]) -> Any:
    fields = {k: options[k] for k in ("model_path", "url", "http_model", "timeout_s", "n_ctx", "n_threads")
              if k in options}
    key = ("llm", tuple(sorted(fields.items())))
    return _cached(key, lambda: make_backend(LLMOptions(**fields)))


def sgg_predictor(checkpoint: str, gates: Mapping[str, Any]) -> Any:
    def make() -> Any:
        from perception.model.predict import Predictor, load_model  # imports torch (the perception extra)

        path = resolve_checkpoint(checkpoint)
        model, _ = load_model(path)
        return Predictor(model, AdmissionConfig(gates["tau_det"], gates["k_rel"]), name=path.name)

    return _cached(("sgg", checkpoint, tuple(sorted(gates.items()))), make)


def pixel_model(path: str) -> nn.Module:
    """The pixel classifier of ``--pixel-objects`` (perception/pixels/net.py), loaded once per process."""
    def make() -> nn.Module:
        from perception.pixels.net import load  # imports torch (the perception extra)

        return load(Path(path))

    made: nn.Module = _cached(("pixels", path), make)
    return made


# ---------------------------------------------------------------------------------------------
# Timing and memory
# ---------------------------------------------------------------------------------------------
def _peak_rss_bytes() -> int:
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def _rss_bytes() -> int | None:
    try:
        with open("/proc/self/statm", encoding="ascii") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


class Modules:
    """Per-module latency [s], calls and the process's memory high-water mark after it [bytes]."""

    def __init__(self) -> None:
        self.modules: dict[str, dict[str, Any]] = {}

    def add(self, name: str, seconds: float, calls: int = 1) -> None:
        m = self.modules.setdefault(name, {"latency_s": 0.0, "calls": 0, "peak_memory_bytes": None})
        m["latency_s"] = round(m["latency_s"] + max(0.0, seconds), 6)
        m["calls"] += calls
        m["peak_memory_bytes"] = _peak_rss_bytes()
        m["rss_bytes"] = _rss_bytes()

    @contextmanager
    def timed(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add(name, time.perf_counter() - t0)

    def copy(self) -> Modules:
        out = Modules()
        out.modules = {k: dict(v) for k, v in self.modules.items()}
        return out
