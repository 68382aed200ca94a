"""The record's TypedDicts against the published schema: every block the schema names is typed,
in :mod:`agrilogic.eval.records.trial_json` and the modules it re-exports (``execution_json``,
``scene_json``) -- a block the schema gains and the types miss fails here."""

from __future__ import annotations

import pytest

from agrilogic.eval.records import execution_json, scene_json, trial_json
from agrilogic.eval.records.lines import trial_schema


def _keys(td: type) -> set[str]:
    return set(td.__annotations__)  # a TypedDict's annotations hold its bases' keys too


@pytest.mark.parametrize(("block", "td"), [
    ("", trial_json.TrialJson), ("execution", trial_json.ExecutionJson), ("config", trial_json.ConfigJson),
    ("scene", trial_json.SceneJson), ("facts", trial_json.FactsJson), ("reference", trial_json.ReferenceJson),
    ("feasibility", trial_json.FeasibilityJson), ("flags", trial_json.FlagsJson), ("timing", trial_json.TimingJson),
])
def test_every_key_the_schema_names_is_typed(block: str, td: type) -> None:
    schema = trial_schema() if not block else trial_schema()["properties"][block]
    named = set(schema.get("properties", {})) | set(schema.get("required", []))
    assert named <= _keys(td), sorted(named - _keys(td))


def test_the_record_is_its_three_parts_in_order() -> None:
    head, blocks, timing = trial_json.RecordHeadJson, trial_json.RecordBlocksJson, trial_json.RecordTimingJson
    assert _keys(trial_json.TrialJson) == _keys(head) | _keys(blocks) | _keys(timing)
    assert not _keys(head) & _keys(blocks) and list(timing.__annotations__) == ["timing"]
    assert _keys(blocks) == {"confidence", "second_view", "occlusion_evidence"}


def test_the_split_modules_are_re_exported() -> None:
    for module in (execution_json, scene_json):
        for name in dir(module):
            if name.endswith("Json") and isinstance(getattr(module, name), type):
                assert getattr(trial_json, name) is getattr(module, name), name
                assert name in trial_json.__all__, name
