"""A campaign folder replayed: the per-planner summary, replay.json and replay.md."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import load_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME  # noqa: E402
from agrilogic.eval.replay.summary import replay_run  # noqa: E402


def test_replay_run_writes_the_summary(run: Path, tmp_path: Path) -> None:
    summary = replay_run(run, tmp_path)
    part = summary["planners"]["rules"]
    assert part["logged_cooperation"] == [0, 2] and part["oracle_cooperation"] == [2, 2]
    assert part["flips"] == 2 and part["flips_resolved"] == 2 and part["reproduced"] == [2, 2]
    assert "asp" in summary["planners"]
    saved = json.loads((tmp_path / "replay.json").read_text())
    assert saved["replay_version"] == 1 and len(saved["flips"]) == summary["planners"]["asp"]["flips"] + 2
    md = (tmp_path / "replay.md").read_text()
    assert "| rules | 2 |" in md and "MC" in md and "UCM" in md
    load_campaign(run / LOG_NAME)  # the log stays a valid campaign


def test_the_flip_table_never_prints_python_none_or_bools() -> None:
    from agrilogic.eval.replay.counterfactual import FlipRow
    from agrilogic.eval.replay.summary import summarise, to_markdown

    flips = [FlipRow("t1", "rules", "missed", "missing_occluded", None, ("add rel(1,occluded,2)",),
                     (None, False, None)),
             FlipRow("t2", "rules", "unnecessary", "spurious_occluded", None, ("drop rel(1,occluded,2)",),
                     ("idle", False, None)),
             FlipRow("t3", "asp", "missed", "missing_occluded", "missed", ("add rel(4,occluded,5)",),
                     ("harvest", True, 4)),
             FlipRow("t4", "asp", "missed", "missing_occluded", None, (), None)]
    md = to_markdown(summarise([], flips))
    for word in ("None", "True", "False", "nan"):
        assert word not in md, md
    assert "| no plan (planning failed) |" in md and "| idle no target coop no |" in md
    assert "| harvest 4 coop yes |" in md and "| nothing to edit | – |" in md
