"""Registering a command apart from running it: the parser names a sub-command's handler, and the
handler's module is imported only when that sub-command runs.

Building the parser (``agrilogic --help``, every command's start-up) then imports argparse and a few
constant modules, not the trial, simulation, planner and motion chain a handler needs. Each parser
module gives a loader per handler module, a function whose body is the import, so the import graph
(tests/test_import_graph.py) still sees the edge::

    def _commands() -> ModuleType:
        # loaded on dispatch, so a command pays only for its own imports
        from agrilogic.eval.campaign import commands
        return commands

    p.set_defaults(func=Lazy(_commands, "cmd_campaign"))

:func:`agrilogic.cli.exit_codes.run_parser` calls ``args.func(args)``; a :class:`Lazy` imports there.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

#: A sub-command's handler: the parsed arguments in, the exit code out.
Handler = Callable[[argparse.Namespace], int]


@dataclass(frozen=True)
class Lazy:
    """The handler ``name`` of the module ``load()`` returns, imported when first called."""

    load: Callable[[], ModuleType]
    name: str

    def resolve(self) -> Handler:
        """Import the handler's module and return the handler; raises AttributeError or TypeError
        when the module has no callable of that name (a registration bug, caught by the tests)."""
        handler: Handler = getattr(self.load(), self.name)
        if not callable(handler):
            raise TypeError(f"{self.load.__qualname__}().{self.name} is not callable")
        return handler

    def __call__(self, args: argparse.Namespace) -> int:
        return int(self.resolve()(args))
