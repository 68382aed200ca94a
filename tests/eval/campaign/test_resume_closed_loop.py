"""A closed-loop campaign stopped between a push and its look (Ctrl-C, SIGTERM: the campaign's
KeyboardInterrupt) resumes into the record an uninterrupted run writes (agrilogic/sim/push_loop.py)."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")
if not all(importlib.util.find_spec(m) for m in ("pinocchio", "ompl")):
    pytest.skip("the robot arms need the motion extra", allow_module_level=True)

import agrilogic.sim.push_loop as push_loop  # noqa: E402
from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.records.log import strip_timing  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

# Seed 14: the first canopy drawn is kept at the default cart stop (no re-draw, no cart stops
# tried: about 4 s a run where seed 13 took about 100 s), and the loop is really closed: the
# first look is still blocked, so two revisions are verified and screened before max_pushes.
CLOSED = Campaign(1, (PlannerSpec("asp"),), TrialConfig(mix="ripe_leaf_occluded=1", loop="closed"), seed=14)


def _lines(run: Path) -> list[str]:
    log = run / LOG_NAME
    return [x for x in log.read_text(encoding="utf-8").splitlines() if x.strip()] if log.exists() else []


def test_a_campaign_stopped_between_a_push_and_its_look_resumes(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    import json

    pushes: list[int] = []

    def stop(*_: Any, **__: Any) -> None:  # the push has run; the scene is not yet looked at
        pushes.append(1)
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(push_loop, "wait_for_rest", stop)
        with pytest.raises(KeyboardInterrupt):
            run_campaign(CLOSED, tmp_path / "stopped", progress=False)
    assert pushes == [1] and _lines(tmp_path / "stopped") == []  # nothing half-written
    run_campaign(CLOSED, tmp_path / "stopped", progress=False)
    run_campaign(CLOSED, tmp_path / "whole", progress=False)
    resumed, whole = (json.loads(_lines(tmp_path / n)[0]) for n in ("stopped", "whole"))
    loop = resumed["execution"]["loop"]
    assert loop["protocol"] == "closed" and len(resumed["execution"]["pushes"]) == loop["max_pushes"]
    assert [r["verdict"] for r in loop["revisions"]] == ["accepted"] * (loop["max_pushes"] - 1)
    assert strip_timing(resumed) == strip_timing(whole)
