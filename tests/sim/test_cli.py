"""agrilogic.sim.cli: ``sim scene|run|pixel-model|view`` are registered, each naming its handler in
agrilogic.sim.commands (the handlers themselves: test_commands.py)."""

from __future__ import annotations

import argparse

import pytest

from agrilogic.cli.dispatch import Lazy
from agrilogic.sim.cli import add_sim_parser


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sim_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


@pytest.mark.parametrize("argv, handler", [
    (["sim", "scene", "--seed", "0", "--out", "b"], "cmd_scene"),
    (["sim", "run", "b", "plan.json"], "cmd_run"),
    (["sim", "view", "b"], "cmd_view"),
    (["sim", "pixel-model", "m.pt"], "cmd_pixel_model"),
])
def test_each_sub_command_names_its_handler(argv: list[str], handler: str) -> None:
    func = _parse(argv).func
    assert isinstance(func, Lazy) and func.name == handler


def test_defaults_of_run() -> None:
    args = _parse(["sim", "run", "b", "plan.json"])
    assert (args.arms, args.seed, args.frame_every, args.push_direction, args.scene) == (
        "robot", 0, 0.1, None, None)  # None: the protocol's default, below
    assert args.tool_tilts is None  # the gate's default (motion/tilt.py)
    assert _parse(["sim", "run", "b", "plan.json", "--tool-tilts", "none"]).tool_tilts == ()


def test_the_push_direction_defaults_to_the_protocols() -> None:
    """Not given, --push-direction is clearing under --loop single (the paper-comparison rows) and
    ranked under --loop closed; given, it is what the user said (agrilogic/sim/push_loop.py)."""
    from agrilogic.sim.push_loop import push_direction_for

    assert push_direction_for("single", None) == "clearing" and push_direction_for("closed", None) == "ranked"
    assert push_direction_for("closed", "clearing") == "clearing" and push_direction_for("single", "paper") == "paper"


def test_a_sub_command_is_required(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        _parse(["sim"])
    assert exc.value.code == 2 and "required" in capsys.readouterr().err
