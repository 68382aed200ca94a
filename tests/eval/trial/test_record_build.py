"""A trial record is built as one typed value and written once (issue #30): run.py builds no
record as an untyped dict, :class:`RecordParts` writes the blocks in the records' order, and the
blocks built here (``config``, ``reference``, ``occlusion_evidence``) keep their keys."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

from agrilogic.eval.trial import record_build, run
from agrilogic.eval.trial.record_build import RecordParts, config_json, evidence_json, reference_json
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec

RUN_PY = Path(inspect.getfile(run))
ORDER = ["schema_version", "trial_id", "seed", "config", "scene", "facts", "reference", "attempts", "plan",
         "failure", "feasibility", "execution", "flags", "baseline", "planner_extra"]


def untyped_records(source: str) -> list[str]:
    """What in ``source`` builds a record as an untyped dict: a ``dict[str, Any]`` (or bare ``dict``)
    annotation anywhere, a ``record[...] = ...`` assignment, and a ``run_trial`` whose return is not
    ``list[TrialJson]``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        ann = node.annotation if isinstance(node, (ast.AnnAssign, ast.arg)) else None
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            ann = node.returns
            if node.name == "run_trial" and (ann is None or ast.unparse(ann) != "list[TrialJson]"):
                found.append(f"line {node.lineno}: run_trial returns {ast.unparse(ann) if ann else 'nothing typed'}")
        if ann is not None and "dict[str,Any]" in ast.unparse(ann).replace(" ", ""):
            found.append(f"line {node.lineno}: {ast.unparse(ann)}")
        if isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Subscript) and isinstance(t.value, ast.Name) and t.value.id == "record":
                    found.append(f"line {node.lineno}: {ast.unparse(t)} = ...")
    return found


def test_run_py_builds_no_untyped_record() -> None:
    assert untyped_records(RUN_PY.read_text(encoding="utf-8")) == []


def test_the_check_finds_the_old_dict_record() -> None:
    old = '''
def run_trial(spec, cfg, planners, run_dir=None) -> list[dict[str, Any]]:
    record: dict[str, Any] = {"schema_version": 1}
    record["confidence"] = conf.to_json()
'''
    assert {int(f.split(":")[0].removeprefix("line ")) for f in untyped_records(old)} == {2, 3, 4}


def test_the_builder_and_run_trial_are_typed_as_the_record() -> None:
    assert inspect.signature(RecordParts.to_json).return_annotation == "TrialJson"
    assert inspect.signature(run.run_trial).return_annotation == "list[TrialJson]"
    assert "dict[str, Any]" not in inspect.getsource(record_build)


def _parts(**blocks: object) -> RecordParts:
    from agrilogic.eval.trial.execution import not_executed
    from agrilogic.eval.trial.planning import Decision

    fields = {"spec": TrialSpec(0, "t0000", 7, "ripe_free"), "label": "asp", "config": {"planner": "asp",
              "perception": "gt"}, "scene": {}, "facts": {"ground_truth": [], "admitted": []},
              "reference": {"task": "idle", "cooperation": False, "target_id": None},
              "decision": Decision((), None, None, None, False, {"cost": None}), "plan": None,
              "feasibility": {"checked": False, "feasible": None}, "execution": not_executed("invalid_plan"),
              "flags": {"psr": False, "fne": False, "cas": False, "hallucination": False},
              "baseline": {"planner": "rules", "task": "idle", "cooperation": False, "target_id": None},
              "confidence": None, "second_view": None, "occlusion_evidence": None,
              "timing": {"total_s": 0.1, "modules": {}}}
    fields.update(blocks)
    return RecordParts(**fields)  # type: ignore[arg-type]


def test_the_record_keeps_the_records_key_order() -> None:
    assert list(_parts().to_json()) == [*ORDER, "timing"]
    with_evidence = _parts(occlusion_evidence={"ground_truth": True, "admitted": False}).to_json()
    assert list(with_evidence) == [*ORDER, "occlusion_evidence", "timing"]
    assert with_evidence["trial_id"] == "t0000-asp" and with_evidence["planner_extra"] == {"cost": None}


def test_config_puts_the_planner_first_and_the_optional_options_last() -> None:
    closed = TrialConfig(loop="closed", at_max_pushes="approach", constants=("max_pushes=2",))
    out = config_json(PlannerSpec("asp"), closed, TrialSpec(3, "t0003", 7, "ripe_free"), None, 2)
    assert list(out)[:5] == ["planner", "label", "decoding", "llm", "perception"]
    assert list(out)[-3:] == ["at_max_pushes", "tool_tilts_deg", "variant"]
    assert out["constants"] == {"max_pushes": "2"} and out["tool_tilts_deg"] is None and out["index"] == 3
    assert "at_max_pushes" not in config_json(PlannerSpec("asp"), TrialConfig(), TrialSpec(0, "t", 1, "x"), None, 0)


def test_reference_defaults_and_evidence_without_a_target() -> None:
    ref = reference_json({"task": "harvest", "cooperation": True, "target_id": 4})
    assert ref["target_id"] == 4 and ref["cooperation_rule"] == "occlusion" and ref["draws"] == []
    assert ref["cooperation_occlusion"] is True and ref["candidates_tried"] == 0
    assert evidence_json(None, [], [], None) is None  # type: ignore[arg-type]
