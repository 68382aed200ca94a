"""One closed-loop trial: the record against the published schema, the report's reading of it,
the Table 4 flags, the paired baseline, timing and memory, determinism, and the LLM's attempts."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator, strip_timing  # noqa: E402
from agrilogic.eval.trial.run import run_trial, validity_flags  # noqa: E402
from agrilogic.eval.trial.spec import (  # noqa: E402
    GT_K_REL,
    PlannerSpec,
    TrialConfig,
    TrialSpec,
)

SMALL = {"width": 160, "height": 90}
PROXY_GT = TrialConfig(perception="gt", arms="proxy", **SMALL)
MODULES_ALWAYS = ("render", "sgg", "facts", "baseline", "plan")

HAS_MOTION = all(__import__("importlib").util.find_spec(m) for m in ("pinocchio", "ompl"))


def spec(scenario: str, index: int = 0, seed: int = 7) -> TrialSpec:
    return TrialSpec(index, f"t{index:04d}", seed, scenario)


@pytest.fixture(scope="module")
def leaf_records(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[dict[str, Any]]]:
    run = tmp_path_factory.mktemp("run")
    return run, run_trial(spec("ripe_leaf_occluded"), PROXY_GT, [PlannerSpec("rules"), PlannerSpec("asp")], run)


def test_records_validate_and_the_report_reads_them(leaf_records: tuple[Path, list[dict[str, Any]]]) -> None:
    run, records = leaf_records
    assert [r["trial_id"] for r in records] == ["t0000-rules", "t0000-asp"]
    validate = record_validator()
    for r in records:
        validate(r)
        trial = record_from_json(r)
        assert trial.task_ref == "harvest" and trial.coop_ref is True
        assert r["config"]["planner"] in ("rules", "asp") and r["config"]["pair"] == "t0000"
        assert r["config"]["gates"] == {"tau_det": 0.05, "k_rel": GT_K_REL}  # gt keeps every relation
        assert r["seed"] == 7 and r["reference"]["matches_scenario"] is True
        assert (run / r["scene"]["image"]).is_file()
        # the admitted FACTs of gt perception are the ground truth's
        assert r["facts"]["admitted"] == r["facts"]["ground_truth"]
        assert r["scene"]["predicted"] is None and r["scene"]["ground_truth"]["objects"]
        assert r["baseline"]["planner"] == "rules" and r["baseline"]["task"] == "harvest"
        assert r["occlusion_evidence"] == {"ground_truth": True, "admitted": True}
        for name in MODULES_ALWAYS:
            m = r["timing"]["modules"][name]
            assert m["latency_s"] >= 0 and m["peak_memory_bytes"] > 0
        assert r["timing"]["total_s"] > 0


def test_the_paired_planners_share_the_observation(leaf_records: tuple[Path, list[dict[str, Any]]]) -> None:
    _, (rules, asp) = leaf_records
    for key in ("facts", "reference", "baseline", "seed"):
        assert rules[key] == asp[key]
    assert rules["scene"]["ground_truth"] == asp["scene"]["ground_truth"]


def test_an_accepted_rule_plan_is_screened_and_executed(leaf_records: tuple[Path, list[dict[str, Any]]]) -> None:
    _, (rules, _) = leaf_records
    assert rules["plan"]["cooperation"] is True and rules["failure"] is None
    assert rules["flags"] == {"psr": True, "fne": True, "cas": True, "hallucination": False}
    fz = rules["feasibility"]
    assert fz["checked"] and fz["feasible"] and fz["screener"] == "proxy"
    assert [s["primitive"] for s in fz["steps"]] == ["push", "approach"]
    ex = rules["execution"]
    assert ex["executed"] and ex["abort_reason"] is None and ex["exec_time_s"] > 0
    assert "execute" in rules["timing"]["modules"]
    attempt = rules["attempts"][0]
    assert attempt["kind"] == "generate" and attempt["prompt"] is None and attempt["parse"]["ok"]


def test_same_trial_same_record_apart_from_timing(leaf_records: tuple[Path, list[dict[str, Any]]],
                                                  tmp_path: Path) -> None:
    run, records = leaf_records
    again = run_trial(spec("ripe_leaf_occluded"), PROXY_GT, [PlannerSpec("rules"), PlannerSpec("asp")], run)
    assert [strip_timing(r) for r in again] == [strip_timing(r) for r in records]
    assert "timing" not in strip_timing(records[0])


def test_idle_is_executed_trivially() -> None:
    (r,) = run_trial(spec("nothing_to_do", seed=3), PROXY_GT, [PlannerSpec("rules")])
    assert r["reference"]["task"] == "idle" and r["reference"]["target_id"] is None
    assert r["plan"]["task"] == "idle"
    assert r["execution"]["executed"] and r["execution"]["success"] and r["execution"]["exec_time_s"] == 0.0
    assert "occlusion_evidence" not in r  # no target, nothing to read off
    record_from_json(r)






# ---------------------------------------------------------------------------------------------
# The LLM planner's attempts, with a scripted backend (no model needed)
# ---------------------------------------------------------------------------------------------






# ---------------------------------------------------------------------------------------------
# Small pieces
# ---------------------------------------------------------------------------------------------




def test_flags_of_a_failed_candidate_are_false() -> None:
    assert validity_flags(None, True) == {"psr": False, "fne": False, "cas": False, "hallucination": True}




def test_confidence_reaches_the_planners_and_the_record(tmp_path: Path) -> None:
    import dataclasses

    cfg = dataclasses.replace(PROXY_GT, perception="noise:paper_sgdet", confidence="conservative",
                              constants=("confidence_band=1000",))
    (asp,) = run_trial(spec("ripe_leaf_occluded"), cfg, [PlannerSpec("asp")], tmp_path)
    record_validator()(asp)
    assert asp["config"]["confidence"] == "conservative"
    assert asp["confidence"]["mode"] == "conservative" and asp["confidence"]["planning"] == "conservative"
    assert "confidence" in asp["timing"]["modules"]
    withheld = asp["confidence"]["outcome"] == "re-observe"
    assert (asp["plan"] is None) == withheld and record_from_json(asp).reobserve is withheld
    (off,) = run_trial(spec("ripe_leaf_occluded"), dataclasses.replace(cfg, confidence="off"),
                       [PlannerSpec("asp")], tmp_path)
    assert "confidence" not in off and "confidence" not in off["timing"]["modules"]
    assert record_from_json(off).reobserve is None
