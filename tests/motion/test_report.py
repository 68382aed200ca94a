"""Text and JSON rendering of gate reports."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agrilogic.plan import Plan
from agrilogic.scene import scene_from_json
from motion.report import FORMAT

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def reports():  # noqa: ANN201
    from motion.embedded import embedded_urdf
    from motion.feasibility import FeasibilityGate
    from motion.gate_config import MotionGateConfig
    from motion.robot import build_robot

    # the camera-facing tool orientation only (Eq. 26), so the stem blocks the approach
    gate = FeasibilityGate(build_robot(embedded_urdf(), "embedded"), seed=0,
                           config=MotionGateConfig(tool_tilts_deg=()))
    out = {}
    for name in ("reach_occluded_fruit", "reach_stem_blocked"):
        scene = json.loads((EXAMPLES / f"{name}.json").read_text())
        plan = json.loads((EXAMPLES / f"{name}.plan.json").read_text())
        out[name] = gate.screen_plan(Plan.from_json(plan), scene_from_json(scene))
    return out


def test_json_is_versioned_and_serialisable(reports) -> None:  # noqa: ANN001
    doc = reports["reach_occluded_fruit"].to_json()
    assert doc["format"] == FORMAT and doc["feasible"] is True
    assert doc["robot"]["source"] == "embedded" and doc["scene_id"] == "reach-occluded-001"
    push = doc["actions"][0]
    first = push["goals"][0]
    assert first["label"] == "push_precontact" and len(first["q_arm_rad"]) == 7
    assert push["path"]["planner"] in ("direct", "RRTConnect") and "push_segment" in push
    assert set(push["timings_ms"]) >= {"ik_ms", "plan_ms", "total_ms"}
    json.dumps(doc)


def test_text_names_verdict_steps_and_violations(reports) -> None:  # noqa: ANN001
    ok = reports["reach_occluded_fruit"].to_text()
    assert ok.startswith("motion feasibility: FEASIBLE") and "step 2 approach primary" in ok
    bad = reports["reach_stem_blocked"].to_text()
    assert "INFEASIBLE" in bad and "error collision_rigid" in bad and "stem 2" in bad
    assert "no solution" in bad
