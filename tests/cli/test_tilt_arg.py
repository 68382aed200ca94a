"""--tool-tilts: parsed without the motion layer, checked, and honoured by check/plan/motion."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from agrilogic.cli.tilt_arg import TILT_MAX_DEG, tool_tilts

ROOT = Path(__file__).resolve().parents[2]
STEM = [str(ROOT / "examples" / "reach_stem_blocked.json"),
        str(ROOT / "examples" / "reach_stem_blocked.plan.json")]


def test_degrees_and_none() -> None:
    assert tool_tilts("15,30") == (15.0, 30.0)
    assert tool_tilts(" 20 ") == (20.0,)
    assert tool_tilts("30,30,15") == (30.0, 15.0)  # repeats dropped, order kept
    assert tool_tilts("none") == () and tool_tilts("NONE") == ()
    assert TILT_MAX_DEG == 60.0


@pytest.mark.parametrize("bad", ["", "x", "15,", "0", "-5", "61", "nan", "inf", "15;30"])
def test_bad_values_are_refused(bad: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError):
        tool_tilts(bad)


def agrilogic(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "agrilogic", *argv], capture_output=True,
                          text=True, cwd=ROOT, timeout=300)


def test_check_with_and_without_tilts_on_the_stem_example() -> None:
    pytest.importorskip("pinocchio")
    pytest.importorskip("ompl")
    paper = agrilogic("check", *STEM, "--feasibility", "--tool-tilts", "none")
    assert paper.returncode == 1 and "feasibility/collision_rigid" in paper.stdout
    assert "stem 2" in paper.stdout
    tilted = agrilogic("check", *STEM, "--feasibility")
    assert tilted.returncode == 0 and "collision_rigid" not in tilted.stdout, tilted.stdout
    motion = agrilogic("motion", *STEM)
    assert motion.returncode == 0 and "tool orientation tilt" in motion.stdout


def test_an_out_of_range_tilt_is_one_usage_line() -> None:
    out = agrilogic("plan", STEM[0], "--planner", "asp", "--feasibility", "--tool-tilts", "90")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines()[-1] == (
        "agrilogic plan: error: argument --tool-tilts: each tilt must be in (0, 60] degrees, got '90'")
