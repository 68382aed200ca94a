"""agrilogic.eval.trial.observe: imperfect perception places what it perceived, in the record."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402

SMALL = {"width": 160, "height": 90}
PROXY_GT = TrialConfig(perception="gt", arms="proxy", **SMALL)


def spec(scenario: str, index: int = 0, seed: int = 7) -> TrialSpec:
    return TrialSpec(index, f"t{index:04d}", seed, scenario)


def test_noise_perception_places_what_it_perceived() -> None:
    cfg = TrialConfig(perception="noise:paper_sgdet", arms="proxy", **SMALL)
    (r,) = run_trial(spec("dense_unripe", seed=11), cfg, [PlannerSpec("rules")])
    record_validator()(r)
    pred, gt = r["scene"]["predicted"], r["scene"]["ground_truth"]
    assert pred is not None and r["config"]["gates"]["k_rel"] == 100
    assert all("center_3d" in o and "depth" in o for o in pred["objects"])
    gt_ids = {o["id"] for o in gt["objects"]}
    assert {o["id"] for o in pred["objects"] if "gt_id" in o} <= gt_ids
    assert r["facts"]["admitted"] != r["facts"]["ground_truth"]
    record_from_json(r)

