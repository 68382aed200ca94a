"""agrilogic.cli.gate_args: the motion gate from --robot / --motion-seed, the seed checked first."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from agrilogic.cli.gate_args import SEED_MAX, feasibility_callback, gate_from_args
from agrilogic.errors import InputError

FIG4 = Path(__file__).resolve().parents[2] / "examples" / "fig4_leaf_occlusion.json"


def test_the_seed_bound_is_ompls_unsigned_32_bit_seed() -> None:
    assert SEED_MAX == 4294967295


@pytest.mark.parametrize("seed", [-1, SEED_MAX + 1])
def test_a_seed_out_of_range_is_refused_before_the_robot_loads(seed: int) -> None:
    args = argparse.Namespace(motion_seed=seed, robot="/no/such/robot.urdf", scene=str(FIG4))
    with pytest.raises(InputError, match="--motion-seed") as exc:
        gate_from_args(args)
    assert str(SEED_MAX) in exc.value.one_line()
    with pytest.raises(InputError, match="--motion-seed"):
        feasibility_callback(args)


def test_tool_tilts_reach_the_gate() -> None:
    pytest.importorskip("pinocchio")
    base = {"motion_seed": 0, "robot": None, "scene": str(FIG4)}
    assert gate_from_args(argparse.Namespace(**base, tool_tilts=())).config.tool_tilts_deg == ()
    assert gate_from_args(argparse.Namespace(**base, tool_tilts=(20.0,))).config.tool_tilts_deg == (20.0,)
    default = gate_from_args(argparse.Namespace(**base, tool_tilts=None)).config.tool_tilts_deg
    assert default == (15.0, 30.0)
