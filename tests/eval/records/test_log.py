"""The JSON Lines campaign log: the published schema, the loader, and its one-line errors."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.log import (
    fact_atom,
    flexible_occluders,
    load_campaign,
    occluded_by_flexible,
    record_from_json,
    strip_timing,
    trial_schema,
)
from agrilogic.ontology import Ontology

RUN = Path(__file__).resolve().parents[1] / "fixtures" / "run"
LOG = RUN / "trials.jsonl"


def first_record() -> dict[str, Any]:
    raw: dict[str, Any] = json.loads(LOG.read_text(encoding="utf-8").splitlines()[0])
    return raw


def test_schema_is_a_valid_draft7_schema_with_the_ontologys_tasks() -> None:
    schema = trial_schema()
    jsonschema.Draft7Validator.check_schema(schema)
    assert tuple(schema["definitions"]["task"]["enum"]) == Ontology.load().tasks


def test_schema_covers_what_the_issue_asks_to_log() -> None:
    props = trial_schema()["properties"]
    for key in ("seed", "config", "facts", "reference", "attempts", "plan", "failure", "feasibility",
                "execution", "timing"):
        assert key in props
    assert set(props["facts"]["required"]) == {"ground_truth", "admitted"}
    attempt = trial_schema()["definitions"]["attempt"]["properties"]
    assert {"prompt", "raw", "parse", "violations", "repair"} <= set(attempt)
    assert "safety_events" in props["execution"]["required"]
    module = props["timing"]["properties"]["modules"]["additionalProperties"]["properties"]
    assert {"latency_s", "peak_memory_bytes"} <= set(module)


def test_fixture_records_validate_and_load() -> None:
    validator = jsonschema.Draft7Validator(trial_schema())
    for line in LOG.read_text(encoding="utf-8").splitlines():
        assert not list(validator.iter_errors(json.loads(line)))
    log = load_campaign(LOG)
    t1, t2, t3 = log.records
    assert len(log.raw) == 3 and log.raw[0]["trial_id"] == "t1"
    assert (t1.target_ref, t1.rule_decision, t1.exec_time_s) == ("3", ("harvest", True, "3"), 9.5)
    assert (t2.coop_pred, t2.hallucination, t2.abort_reason) == (False, True, "infeasible")
    assert (t2.occluded_fact_gt, t2.occluded_fact_admitted) == (True, False)  # the relation was not admitted
    assert t3.task_pred is None and t3.coop_pred is None and t3.abort_reason == "invalid_plan"
    assert (t3.occluded_fact_gt, t3.occluded_fact_admitted) == (False, False)  # derived from the FACT sets


def test_safety_events_set_the_risk_flag() -> None:
    raw = first_record()
    raw["execution"]["safety_events"] = [{"t_s": 1.2, "kind": "rigid_contact"}]
    assert record_from_json(raw).safety_risk


def test_occluded_by_flexible_needs_a_flexible_occluder() -> None:
    atoms = ["attr(7,flexible)", "attr(8,rigid)", "rel(3,occluded,7)", "rel(4,occluded,8)"]
    assert occluded_by_flexible(atoms, 3)
    assert not occluded_by_flexible(atoms, 4)  # a stem does not ask for the second arm
    assert not occluded_by_flexible(atoms, 5)


def _write(tmp_path: Path, lines: list[str]) -> Path:
    path = tmp_path / "trials.jsonl"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_broken_logs_name_file_and_line(tmp_path: Path) -> None:
    good = json.dumps(first_record())
    no_flags = first_record()
    del no_flags["flags"]
    contradictory = first_record()
    contradictory["execution"]["executed"] = False
    cases = [
        (["{not json"], ":1: not JSON"),
        ([good, "", json.dumps(no_flags)], ":3: not a trial record"),
        ([good, good], ":2:trial_id: duplicate trial id 't1' (first on line 1)"),
        ([json.dumps(contradictory)], ":1:success: true although executed is false"),
    ]
    for lines, says in cases:
        path = _write(tmp_path, lines)
        with pytest.raises(InputError) as info:
            load_campaign(path)
        assert info.value.one_line().startswith(f"{path}{says}"), info.value.one_line()
    with pytest.raises(InputError, match="no trial records"):
        load_campaign(_write(tmp_path, [""]))
    with pytest.raises(InputError, match="cannot read the campaign log"):
        load_campaign(tmp_path / "missing.jsonl")


def _reobserved() -> dict[str, Any]:
    """t1 as a --confidence reobserve run logs it when the check withholds the plan."""
    raw = first_record()
    candidate = raw["plan"]
    raw["plan"], raw["failure"] = None, None
    raw["execution"] = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                        "effect": "re-observe: the decision rests on uncertain FACTs rel(3,occluded,7)",
                        "safety_events": []}
    raw["config"]["confidence"] = "reobserve"
    raw["confidence"] = {"mode": "reobserve", "planning": "standard", "outcome": "re-observe",
                         "uncertain_facts": ["rel(3,occluded,7)"], "candidate_plan": candidate}
    return raw


def test_new_fields_are_in_the_schema_and_read() -> None:
    validator = jsonschema.Draft7Validator(trial_schema())
    raw = _reobserved()
    assert not list(validator.iter_errors(raw))
    t = record_from_json(raw)
    assert t.reobserve is True and t.task_pred is None and not t.executed and t.abort_reason is None
    raw["confidence"]["outcome"] = "plan"
    raw["plan"], raw["execution"] = first_record()["plan"], first_record()["execution"]
    assert record_from_json(raw).reobserve is False
    raw["confidence"]["outcome"] = "maybe"
    assert list(validator.iter_errors(raw))  # the outcome is a closed vocabulary


def test_old_records_stay_readable() -> None:
    t = record_from_json(first_record())  # no confidence, no label, no skipped: as logged before
    assert t.reobserve is None and t.execution_skipped is False and t.planner == "llm"


def test_a_skipped_execution_and_the_planner_label_are_read() -> None:
    raw = first_record()
    raw["config"]["label"] = "llm-grammar"
    raw["execution"] = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                        "effect": None, "safety_events": [], "skipped": True}
    assert not list(jsonschema.Draft7Validator(trial_schema()).iter_errors(raw))
    t = record_from_json(raw)
    assert t.execution_skipped and t.planner == "llm-grammar"
    del raw["execution"]["skipped"]  # neither executed, nor aborted, nor skipped: refused
    with pytest.raises(InputError, match="abort_reason: empty although executed is false"):
        record_from_json(raw)


def test_a_reobserve_with_a_released_plan_is_refused() -> None:
    raw = _reobserved()
    raw["plan"] = raw["confidence"]["candidate_plan"]
    with pytest.raises(InputError, match="reobserve: true although task_pred is given"):
        record_from_json(raw)


# ---------------------------------------------------------------------------
# Hostile logs (issue #16): a record's atoms never reach the program as text; bounded JSON lines
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("text", ['obj(1,fruit). #include "/dev/zero". attr(1,red)', "obj(1,fruit). x(",
                                  '"string"', "42", "a("])
def test_a_record_atom_must_be_one_term(text: str) -> None:
    with pytest.raises(InputError, match="not a FACT atom"):
        fact_atom(text)
    with pytest.raises(InputError, match="not a FACT atom"):
        flexible_occluders(["obj(2,leaf)", "attr(2,flexible)", text])


def test_record_atoms_are_reparsed_in_canonical_form() -> None:
    assert str(fact_atom("rel( 1 , occluded , 2 )")) == "rel(1,occluded,2)"
    assert flexible_occluders(["obj(1,fruit)", "obj(2,leaf)", "attr(2,flexible)", "rel(1,occluded,2)"]) == {(1, 2)}


@pytest.mark.parametrize(("line", "says"), [
    ("[" * 10_000 + "]" * 10_000, ":1: not JSON (nested deeper than 32 levels)"),
    ('{"trial_id": ' + "9" * 5000 + "}", ":1: not JSON (an integer with more than 4,300 digits)"),
])
def test_hostile_lines_are_one_input_error(tmp_path: Path, line: str, says: str) -> None:
    path = _write(tmp_path, [line])
    with pytest.raises(InputError) as info:
        load_campaign(path)
    assert info.value.one_line() == f"{path}{says}"


def test_a_log_that_is_not_utf8_is_an_input_error(tmp_path: Path) -> None:
    path = tmp_path / "trials.jsonl"
    path.write_bytes(b'{"trial_id": "\xff"}\n')
    with pytest.raises(InputError, match="not UTF-8 text"):
        load_campaign(path)


def _key(r: dict[str, Any]) -> tuple[str, str]:
    cfg = r.get("config") or {}
    return str(cfg.get("pair", r.get("trial_id"))), str(cfg.get("label", cfg.get("planner")))


def test_split_duplicates_keeps_the_first_and_sorts_the_repeats() -> None:
    from agrilogic.eval.records.log import split_duplicates

    records = [json.loads(line) for line in LOG.read_text().splitlines()]
    retimed = json.loads(json.dumps(records[0]))
    retimed["timing"] = {"total_ms": 1.0}  # only a timing field differs: identical
    changed = json.loads(json.dumps(records[1]))
    changed["flags"]["psr"] = not changed["flags"]["psr"]  # a different outcome: conflicting
    kept, dup = split_duplicates([records[0], records[1], retimed, records[2], changed], _key)
    assert kept == records and dup.count == 2
    assert dup.identical == (retimed,) and dup.conflicting == (changed,) and dup.trials == ("t1", "t2")
    line = dup.summary("aside.jsonl")
    assert line.startswith("2 duplicate record(s) of 2 trial(s) (t1, t2): kept the first record of each")
    assert "1 identical repeat(s) dropped, 1 differing repeat(s) moved to aside.jsonl" in line
    assert split_duplicates(records, _key)[1].count == 0


def test_a_target_planned_on_a_perceived_graph_is_compared_by_its_ground_truth_id() -> None:
    raw = copy.deepcopy(first_record())
    ref_target = raw["reference"]["target_id"]
    assert ref_target is not None and raw["plan"] is not None
    perceived = 900 + int(ref_target)  # the perception stage numbers its detections its own way
    raw["plan"]["target_id"] = perceived
    raw["scene"]["predicted"] = {"objects": [{"id": perceived, "gt_id": ref_target}, {"id": 7, "gt_id": None}]}
    t = record_from_json(raw)
    assert t.target_pred == t.target_ref == str(ref_target)
    raw["plan"]["target_id"] = 7  # a false detection names no ground-truth object
    assert record_from_json(raw).target_pred == "false:7"
    del raw["scene"]["predicted"]  # planned on the ground truth: ids as logged
    assert record_from_json(raw).target_pred == "7"


def test_targets_are_read_through_their_detections_ground_truth_id_trial_by_trial() -> None:
    base = copy.deepcopy(first_record())
    ref = base["reference"]
    ref.update(target_id=7, task="harvest", cooperation=False)
    objs = [{"id": 0, "gt_id": 7}, {"id": 1, "gt_id": 3}, {"id": 2}]  # 2: a false detection
    got = []
    for target, task in ((0, "harvest"), (1, "harvest"), (2, "harvest"), (0, "thin")):
        raw = copy.deepcopy(base)
        raw["plan"].update(target_id=target, task=task, cooperation=False)
        raw["scene"]["predicted"] = {"objects": objs}
        got.append(record_from_json(raw))
    assert [t.target_agrees for t in got] == [True, False, False, True]  # a and d hit 7
    assert [t.target_agrees and t.task_agrees and t.coop_agrees for t in got] == [True, False, False, False]
    same = copy.deepcopy(base)  # ids that already are ground-truth ids read as logged
    same["plan"].update(target_id=7, task="harvest", cooperation=False)
    same["scene"]["predicted"] = {"objects": [{"id": 7, "gt_id": 7}, {"id": 9}]}
    assert record_from_json(same).target_agrees


def test_strip_timing_keeps_simulated_time() -> None:
    rec = {"timing": {"total_s": 1}, "execution": {"exec_time_s": 2.0},
           "attempts": [{"latency_s": 0.1, "generation_s": 0.1, "raw": "x"}]}
    assert strip_timing(rec) == {"execution": {"exec_time_s": 2.0}, "attempts": [{"raw": "x"}]}


def test_strip_timing_drops_a_views_wall_times() -> None:
    """A second view's (and a look's) render, model and total wall times are not part of what
    two runs of one trial must share; what it saw is."""
    rec = {"second_view": {"render_s": 0.8, "perceive_s": 1.1, "seconds": 1.9, "objects": 12,
                           "fusion": {"matched": 9}}}
    assert strip_timing(rec) == {"second_view": {"objects": 12, "fusion": {"matched": 9}}}


@pytest.mark.parametrize("objects", [[{"class": "fruit"}], "x", [{"id": "1"}], [1]])
def test_a_perceived_graph_without_object_ids_is_one_line(objects: Any) -> None:
    raw = first_record()
    raw["scene"] = {**(raw.get("scene") or {}), "predicted": {"objects": objects, "relations": []}}
    with pytest.raises(InputError, match=r"^r:7:scene.predicted: not a scene graph"):
        record_from_json(raw, "r:7")
