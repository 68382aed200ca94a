"""Start-up: building the parser (every ``agrilogic`` command, ``--help`` included) imports no
handler and nothing a handler needs; a command imports only its own handler's modules.

Each case runs in a fresh interpreter, so what this test session already imported does not count.
A test of what is imported, not a timing (benchmark with ``python -X importtime -c 'import
agrilogic.cli'``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"
FIG4_PLAN = ROOT / "examples" / "fig4_leaf_occlusion.plan.json"
#: What building the parser must not import: every handler module, the trial, simulation,
#: planner and motion chain behind them, and the optional extras.
HEAVY = (
    "agrilogic.cli.commands", "agrilogic.cli.plan_commands", "agrilogic.cli.gate_args",
    "agrilogic.eval.campaign.commands", "agrilogic.eval.report.commands", "agrilogic.eval.results.commands",
    "agrilogic.sim.commands", "perception.commands",
    "agrilogic.eval.trial.run", "agrilogic.eval.trial.spec", "agrilogic.eval.campaign.runner",
    "agrilogic.eval.report.writer", "agrilogic.sim.bundle", "agrilogic.planners.llm", "motion.feasibility",
    "perception.noise", "numpy", "mujoco", "torch", "llama_cpp", "ray", "matplotlib",
)


def _loaded(code: str) -> set[str]:
    """The modules of HEAVY that are in ``sys.modules`` after ``code`` runs in a fresh interpreter."""
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120,
                         cwd=ROOT, check=True)
    return set(json.loads(res.stdout.splitlines()[-1])) & set(HEAVY)


def test_building_the_parser_imports_no_handler() -> None:
    assert _loaded("import agrilogic.cli\nagrilogic.cli.build_parser()") == set()


def test_the_standalone_sgg_parser_imports_no_handler() -> None:
    code = "import argparse, perception.cli\nperception.cli.add_sgg_parser(argparse.ArgumentParser().add_subparsers())"
    assert _loaded(code) == set()


@pytest.mark.parametrize("argv", [["--help"], ["check", "--help"], ["campaign", "sweep", "--help"],
                                  ["sgg", "train", "--help"], ["sim", "run", "--help"]])
def test_help_imports_no_handler(argv: list[str]) -> None:
    code = ("import contextlib, io\nfrom agrilogic.cli import main\n"
            f"with contextlib.redirect_stdout(io.StringIO()):\n    main({argv!r})")
    assert _loaded(code) == set()


def test_a_command_imports_only_its_own_handler() -> None:
    """``rules`` and a plain ``check`` run the verifier alone: no planner, no motion layer."""
    main = "import contextlib, io\nfrom agrilogic.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
    assert _loaded(main + "    main(['rules'])") == {"agrilogic.cli.commands"}
    assert _loaded(main + f"    main(['check', {str(FIG4)!r}, {str(FIG4_PLAN)!r}])") == {"agrilogic.cli.commands"}
    loaded = _loaded(main + f"    main(['plan', {str(FIG4)!r}])")
    assert {"agrilogic.cli.commands", "agrilogic.cli.plan_commands", "agrilogic.planners.llm"} <= loaded
    assert "agrilogic.sim.commands" not in loaded and "agrilogic.eval.campaign.commands" not in loaded
