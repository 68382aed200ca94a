"""--solve-timeout: every clingo grounding and solve has a wall-clock bound, with real clingo.

A solve past the bound is interrupted and the process goes on; a grounding past it cannot be
stopped (clingo 5.8), so the watchdog ends the process with exit 2 and one line naming the
program part being grounded. The runaway cases run as subprocesses for that reason."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from agrilogic.errors import SolveTimeout
from agrilogic.facts import FactSet
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.solve_bound import DEFAULT_SOLVE_TIMEOUT_S, bounded, watchdog
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[2]
BROKEN = ROOT / "tests" / "fixtures" / "broken"
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"
FIG4_PLAN = ROOT / "examples" / "fig4_leaf_occlusion.plan.json"


def test_bounded_passes_values_and_exceptions_through() -> None:
    assert bounded(lambda: 41 + 1, 5.0, "x") == 42
    assert bounded(lambda: "direct", None, "x") == "direct"
    with pytest.raises(ZeroDivisionError):
        bounded(lambda: 1 // 0, 5.0, "x")


def test_an_interruptible_call_past_the_bound_is_interrupted_and_raises() -> None:
    stop = threading.Event()
    start = time.perf_counter()
    with pytest.raises(SolveTimeout, match=r"^waiting ran past the 0.2 s bound \(--solve-timeout\)"):
        bounded(lambda: stop.wait(10.0), 0.2, "waiting", interrupt=stop.set)
    assert stop.is_set() and time.perf_counter() - start < 2.0
    assert bounded(lambda: 7, 1.0, "x") == 7


def test_an_uninterruptible_call_past_the_bound_goes_to_the_runaway_handler(
        monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[SolveTimeout] = []
    monkeypatch.setattr(watchdog(), "on_runaway", seen.append)  # the real one ends the process
    assert bounded(lambda: time.sleep(0.5) or "done", 0.1, "grounding part base") == "done"
    assert [e.what for e in seen] == ["grounding part base"] and seen[0].timeout_s == 0.1


def test_a_slow_solve_is_interrupted_and_the_process_goes_on() -> None:
    from agrilogic.facts import build_facts
    from agrilogic.scene import load_scene

    facts: FactSet = build_facts(load_scene(FIG4))
    plan = json.loads(FIG4_PLAN.read_text())
    slow = Verifier(RuleSet.load([BROKEN / "slow_solve.lp"], solve_timeout_s=1.0))
    start = time.perf_counter()
    with pytest.raises(SolveTimeout) as err:
        slow.check(facts, plan)
    assert time.perf_counter() - start < 8.0
    message = err.value.one_line()
    assert message.startswith("solving the verify program (files ") and "slow_solve.lp" in message
    assert Verifier(RuleSet.load(solve_timeout_s=1.0)).check(facts, plan).valid


def test_the_default_bound_is_on_and_can_be_lifted() -> None:
    assert RuleSet.load().solve_timeout_s == DEFAULT_SOLVE_TIMEOUT_S
    assert RuleSet.load(solve_timeout_s=None).solve_timeout_s is None
    from agrilogic.errors import RulesError

    with pytest.raises(RulesError, match="--solve-timeout must be a number of seconds > 0"):
        RuleSet.load(solve_timeout_s=0.0)


def run_cli(*args: str, timeout: float = 60) -> tuple[int, str, float]:
    start = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "agrilogic", *args], cwd=ROOT, capture_output=True, text=True,
                         timeout=timeout, check=False)
    return res.returncode, res.stderr, time.perf_counter() - start


@pytest.mark.parametrize(("args", "part"), [
    (("plan", str(FIG4), "--planner", "asp", "--rules", str(BROKEN / "runaway_ground.lp")),
     "grounding the planner program (part base; files "),
    (("check", str(FIG4), str(FIG4_PLAN), "--rules", str(BROKEN / "huge_range.lp")),
     "grounding the verify program (part base; files "),
    (("plan", str(FIG4), "--planner", "asp", "-c", "max_actions=100000"),
     "grounding the planner program (part base; files asp/agronomy.lp, asp/domain.lp"),
])
def test_a_runaway_grounding_ends_the_command_with_exit_2(args: tuple[str, ...], part: str) -> None:
    rc, err, seconds = run_cli(*args, "--solve-timeout", "1.5")
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith(f"agrilogic: error: {part}"), err
    assert "ran past the 1.5 s bound (--solve-timeout)" in err and "Traceback" not in err
    assert seconds < 20  # interpreter start + 1.5 s, not the minutes (and GBs) it would take


def test_a_slow_solve_on_the_command_line_is_exit_2() -> None:
    rc, err, _ = run_cli("check", str(FIG4), str(FIG4_PLAN), "--rules", str(BROKEN / "slow_solve.lp"),
                         "--solve-timeout", "1")
    assert rc == 2 and err.startswith("agrilogic: error: solving the verify program"), err


def test_help_states_the_bound() -> None:
    res = subprocess.run([sys.executable, "-m", "agrilogic", "plan", "--help"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60, check=False)
    text = " ".join(res.stdout.split())
    assert f"--solve-timeout S wall-clock bound on each clingo grounding and each solve [s] (default " \
           f"{DEFAULT_SOLVE_TIMEOUT_S:g})" in text


def test_a_huge_scene_with_every_relation_admitted_is_stopped(tmp_path: Path) -> None:
    # 10,000 objects, every relation kept (--k-rel 1000000): without a bound the asp planner ran
    # until memory ran out; with one it stops at the bound, in grounding or in solving.
    objects = [{"id": i, "class": "fruit" if i % 2 else "leaf", "bbox": [i % 1000, i // 1000, i % 1000 + 9,
                i // 1000 + 9], **({"attributes": ["red" if i % 4 == 1 else "green"]} if i % 2 else {})}
               for i in range(1, 10_001)]
    relations = [{"subject": i, "predicate": "occluded", "object": i + 1} for i in range(1, 10_000, 2)]
    relations += [{"subject": i, "predicate": "near", "object": i + 2} for i in range(1, 9_998, 2)]
    scene = tmp_path / "huge.json"
    scene.write_text(json.dumps({"scene_id": "huge", "objects": objects, "relations": relations}))
    rc, err, _ = run_cli("plan", str(scene), "--planner", "asp", "--k-rel", "1000000", "--solve-timeout", "1",
                         timeout=120)
    assert rc == 2 and "the planner program" in err and "ran past the 1 s bound (--solve-timeout)" in err, err
