"""agrilogic.cli.dispatch: a registered handler is imported when its sub-command runs, and every
handler the parsers register resolves to a callable."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from types import ModuleType

import pytest

from agrilogic.cli import build_parser, dispatch
from agrilogic.cli.dispatch import Lazy

#: Optional extras a handler module may need; a machine without one cannot resolve those handlers.
EXTRAS = ("mujoco", "torch", "torchvision", "llama_cpp", "ray", "pinocchio", "ompl")


def _handlers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()) -> Iterator[tuple[str, object]]:
    """(command path, its ``func`` default) for every parser and sub-parser below ``parser``."""
    func = parser.get_default("func")
    if func is not None:
        yield " ".join(path), func
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _handlers(sub, (*path, name))


def test_lazy_imports_on_call_and_passes_the_exit_code() -> None:
    loads: list[str] = []

    def load() -> ModuleType:
        loads.append("loaded")
        module = ModuleType("probe")
        module.cmd_probe = lambda args: args.code  # type: ignore[attr-defined]
        return module

    handler = Lazy(load, "cmd_probe")
    assert loads == []  # registering loads nothing
    assert handler(argparse.Namespace(code=4)) == 4 and loads == ["loaded"]


def test_lazy_refuses_a_name_that_is_not_a_handler() -> None:
    with pytest.raises(AttributeError):
        Lazy(lambda: dispatch, "cmd_missing").resolve()
    with pytest.raises(TypeError, match="not callable"):
        Lazy(lambda: dispatch, "__doc__").resolve()


def test_every_registered_handler_resolves_to_a_callable() -> None:
    found = dict(_handlers(build_parser()))
    assert {"facts", "plan", "check", "explain", "why", "motion", "rules", "schema", "report", "results",
            "campaign", "campaign sweep", "campaign replay", "campaign operating-point", "sim scene", "sim run",
            "sim view", "sim pixel-model", "bag info", "bag plan",
            "sgg train", "sgg eval", "sgg predict", "sgg import", "sgg export", "sgg eval-coco",
            "sgg perturb", "sgg seal"} == set(found)
    for command, func in found.items():
        assert isinstance(func, Lazy), f"{command}: registered eagerly ({func!r})"
        try:
            assert callable(func.resolve()), command
        except ModuleNotFoundError as exc:  # an optional extra this machine lacks
            assert exc.name is not None and exc.name.split(".")[0] in EXTRAS, f"{command}: {exc}"
