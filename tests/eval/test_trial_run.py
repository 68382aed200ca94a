"""One closed-loop trial: the record against the published schema, the report's reading of it,
the Table 4 flags, the paired baseline, timing and memory, determinism, and the LLM's attempts."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval import trial_run  # noqa: E402
from agrilogic.eval.campaign_log import _validator, record_from_json  # noqa: E402
from agrilogic.eval.trial_run import (  # noqa: E402
    GT_K_REL,
    PlannerSpec,
    TrialConfig,
    TrialSpec,
    parse_perception,
    resolve_checkpoint,
    run_trial,
    strip_timing,
    validity_flags,
)
from agrilogic.planners.llm.backend import Generation  # noqa: E402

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
    validate = _validator()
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


def test_noise_perception_places_what_it_perceived() -> None:
    cfg = TrialConfig(perception="noise:paper_sgdet", arms="proxy", **SMALL)
    (r,) = run_trial(spec("dense_unripe", seed=11), cfg, [PlannerSpec("rules")])
    _validator()(r)
    pred, gt = r["scene"]["predicted"], r["scene"]["ground_truth"]
    assert pred is not None and r["config"]["gates"]["k_rel"] == 100
    assert all("center_3d" in o and "depth" in o for o in pred["objects"])
    gt_ids = {o["id"] for o in gt["objects"]}
    assert {o["id"] for o in pred["objects"] if "gt_id" in o} <= gt_ids
    assert r["facts"]["admitted"] != r["facts"]["ground_truth"]
    record_from_json(r)


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra (pinocchio, ompl)")
def test_robot_arms_are_screened_by_the_motion_gate() -> None:
    cfg = TrialConfig(perception="gt", arms="robot", **SMALL)
    (r,) = run_trial(spec("ripe_free", seed=2), cfg, [PlannerSpec("rules")])
    _validator()(r)
    fz = r["feasibility"]
    assert fz["checked"] and fz["screener"] == "robot"
    assert all(s["ik_ok"] is not None for s in fz["steps"])
    ex = r["execution"]
    if fz["feasible"]:
        assert ex["executed"] and ex.get("mode") == "robot"
    else:
        assert ex["abort_reason"] == "infeasible" and not r["flags"]["fne"]
    assert r["config"]["robot"].startswith("agrilogic_dual_arm_embedded")
    record_from_json(r)


# ---------------------------------------------------------------------------------------------
# The LLM planner's attempts, with a scripted backend (no model needed)
# ---------------------------------------------------------------------------------------------
class ScriptedBackend:
    """Answers the attempts in order: not JSON, a hallucinated target, then the rule plan."""

    name = "scripted"

    def __init__(self, answers: list[str]) -> None:
        self.answers = answers
        self.prompts: list[str] = []

    def generate(self, request: Any) -> Generation:
        self.prompts.append(request.prompt)
        text = self.answers[min(len(self.prompts) - 1, len(self.answers) - 1)]
        return Generation(text, "stop", len(request.prompt) // 4, len(text) // 4, 0.001)


def test_llm_attempts_are_logged_with_prompts_repairs_and_hallucination(monkeypatch: pytest.MonkeyPatch) -> None:
    (ref,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("rules")])
    good = json.dumps(ref["plan"])
    bad = json.dumps({**ref["plan"], "target_id": 999,
                      "actions": [{"primitive": "approach", "arm": "primary", "object_id": 999}]})
    backend = ScriptedBackend(["I think the robot should harvest.", bad, good])
    monkeypatch.setattr(trial_run, "_llm_backend", lambda options: backend)
    (r,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("llm", "free", {"max_repairs": 3})])
    _validator()(r)
    assert r["trial_id"] == "t0000-llm-free" and r["config"]["decoding"] == "free"
    assert [a["kind"] for a in r["attempts"]] == ["generate", "repair", "repair"]
    first, second, third = r["attempts"]
    assert not first["parse"]["ok"] and "not JSON" in first["parse"]["error"] and first["repair"]
    assert second["parse"]["ok"] and second["hallucinated"] and second["violations"]
    assert third["parse"]["ok"] and not third["violations"] and third["repair"] is None
    assert all(a["prompt"] for a in r["attempts"]) and first["raw"].startswith("I think")
    assert r["plan"] == ref["plan"] and r["failure"] is None
    assert r["flags"]["hallucination"] is True and r["flags"]["psr"] and r["flags"]["cas"]
    assert {"plan", "repair", "verify"} <= set(r["timing"]["modules"])
    assert r["timing"]["modules"]["repair"]["calls"] == 2
    assert record_from_json(r).hallucination


def test_llm_planning_failure_is_an_invalid_plan_abort(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(trial_run, "_llm_backend", lambda options: ScriptedBackend(["{"]))
    (r,) = run_trial(spec("ripe_free", seed=5), PROXY_GT, [PlannerSpec("llm", "schema", {"max_repairs": 1})])
    assert r["plan"] is None and r["failure"]["stage"] == "parse"
    assert r["execution"] == {"executed": False, "success": False, "abort_reason": "invalid_plan",
                              "exec_time_s": None, "effect": None, "safety_events": []}
    assert r["flags"] == {"psr": False, "fne": False, "cas": False, "hallucination": False}
    t = record_from_json(r)
    assert t.task_pred is None and t.abort_reason == "invalid_plan"


# ---------------------------------------------------------------------------------------------
# Small pieces
# ---------------------------------------------------------------------------------------------
def test_perception_specs() -> None:
    assert parse_perception("gt") == ("gt", None, 1.0)
    assert parse_perception("noise:mild") == ("noise", "mild", 1.0)
    assert parse_perception("noise:paper_sgdet@0.5") == ("noise", "paper_sgdet", 0.5)
    assert parse_perception("sgg:run1") == ("sgg", "run1", 1.0)
    for bad in ("noise:nope", "noise:mild@x", "noise:mild@-1", "camera", "sgg:"):
        with pytest.raises(InputError):
            parse_perception(bad)


def test_a_missing_checkpoint_is_one_clean_line(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        resolve_checkpoint(str(tmp_path / "no-such-model"))
    line = exc.value.one_line()
    assert "\n" not in line and "no model folder" in line and "agrilogic sgg train" in line
    (tmp_path / "m").mkdir()
    with pytest.raises(InputError, match="config.json"):
        resolve_checkpoint(str(tmp_path / "m"))


def test_flags_of_a_failed_candidate_are_false() -> None:
    assert validity_flags(None, True) == {"psr": False, "fne": False, "cas": False, "hallucination": True}


def test_strip_timing_keeps_simulated_time() -> None:
    rec = {"timing": {"total_s": 1}, "execution": {"exec_time_s": 2.0},
           "attempts": [{"latency_s": 0.1, "generation_s": 0.1, "raw": "x"}]}
    assert strip_timing(rec) == {"execution": {"exec_time_s": 2.0}, "attempts": [{"raw": "x"}]}


def test_confidence_reaches_the_planners_and_the_record(tmp_path: Path) -> None:
    import dataclasses

    cfg = dataclasses.replace(PROXY_GT, perception="noise:paper_sgdet", confidence="conservative",
                              constants=("confidence_band=1000",))
    (asp,) = run_trial(spec("ripe_leaf_occluded"), cfg, [PlannerSpec("asp")], tmp_path)
    _validator()(asp)
    assert asp["config"]["confidence"] == "conservative"
    assert asp["confidence"]["mode"] == "conservative" and asp["confidence"]["planning"] == "conservative"
    assert "confidence" in asp["timing"]["modules"]
    withheld = asp["confidence"]["outcome"] == "re-observe"
    assert (asp["plan"] is None) == withheld and record_from_json(asp).reobserve is withheld
    (off,) = run_trial(spec("ripe_leaf_occluded"), dataclasses.replace(cfg, confidence="off"),
                       [PlannerSpec("asp")], tmp_path)
    assert "confidence" not in off and "confidence" not in off["timing"]["modules"]
    assert record_from_json(off).reobserve is None
