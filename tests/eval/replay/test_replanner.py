"""Re-planning a logged trial: a decision's agreement with the reference reads a perceived target
through its ground-truth id."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.replay.replanner import agrees as _agrees  # noqa: E402


def test_a_logged_target_on_a_perceived_graph_agrees_by_its_ground_truth_id():
    ref = {"task": "harvest", "cooperation": True, "target_id": 4}
    assert not _agrees(("harvest", True, 904), ref)["decision"]  # perceived id, read as is
    assert _agrees(("harvest", True, 904), ref, {"904": "4"})["decision"]
    assert not _agrees(("harvest", True, 7), ref, {"7": "false:7"})["target"]  # a false detection
