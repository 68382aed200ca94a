"""benchmarks/records_diff.py: two campaign runs compared record by record, the timing fields ignored."""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import records_diff as rd  # noqa: E402

from agrilogic.eval.records.log import TIMING_KEYS  # noqa: E402


def _record(trial_id: str = "t0000-rules") -> dict[str, object]:
    return {
        "schema_version": 1, "trial_id": trial_id, "seed": 7,
        "plan": {"task": "prune", "target": 3, "actions": [{"primitive": "cut", "arm": "left"}]},
        "execution": {"exec_time_s": 2.5, "safety_events": [{"t_s": 0.4, "kind": "contact"}]},
        "attempts": [{"raw": "x", "latency_s": 0.31, "verification_s": 0.002}],
        "timing": {"total_s": 3.1, "modules": {"plan": {"latency_s": 0.1, "calls": 2, "peak_memory_bytes": 9}}},
        "wall_s": 3.5,
    }


def _retimed(rec: dict[str, object]) -> dict[str, object]:
    other = copy.deepcopy(rec)
    other["timing"] = {"total_s": 9.9, "modules": {"plan": {"latency_s": 5.0, "calls": 1, "peak_memory_bytes": 1}}}
    other["wall_s"] = 12.0
    other["attempts"][0]["latency_s"] = 4.0  # type: ignore[index]
    other["attempts"][0]["verification_s"] = 0.5  # type: ignore[index]
    return other


def _write(folder: Path, records: list[dict[str, object]]) -> Path:
    folder.mkdir()
    (folder / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


def test_timing_keys_are_the_projects() -> None:
    assert rd.TIMING_KEYS == TIMING_KEYS


def test_records_differing_only_in_timings_are_the_same(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = [_record(), _record("t0000-asp")]
    b = [_retimed(r) for r in a]
    assert rd.diff_runs(a, b) == []
    assert rd.main([str(_write(tmp_path / "a", a)), str(_write(tmp_path / "b", b))]) == 0
    assert capsys.readouterr().out.startswith("same: 2 records")


def test_timings_count_with_keep_timings(tmp_path: Path) -> None:
    a = [_record()]
    assert rd.main([str(_write(tmp_path / "a", a)), str(_write(tmp_path / "b", [_retimed(a[0])])),
                    "--keep-timings"]) == 1


def test_a_different_plan_is_different(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a = [_record()]
    b = [_retimed(a[0])]
    b[0]["plan"]["actions"][0]["arm"] = "right"  # type: ignore[index]
    assert rd.diff_runs(a, b) == ['t0000-rules.plan.actions[0].arm: "left" != "right"']
    assert rd.main([str(_write(tmp_path / "a", a)), str(_write(tmp_path / "b", b))]) == 1
    assert 'plan.actions[0].arm: "left" != "right"' in capsys.readouterr().out


def test_simulated_times_are_not_timings() -> None:
    a = [_record()]
    b = copy.deepcopy(a)
    b[0]["execution"]["safety_events"][0]["t_s"] = 0.5  # type: ignore[index]
    assert rd.diff_runs(a, b) == ["t0000-rules.execution.safety_events[0].t_s: 0.4 != 0.5"]


def test_paired_by_trial_id_whatever_the_order() -> None:
    a = [_record("t0"), _record("t1")]
    assert rd.diff_runs(a, list(reversed(a))) == []
    assert rd.diff_runs(a, a[:1]) == ["t1: missing in B"]


def test_types_keys_and_lengths() -> None:
    assert rd.diff_paths({"n": 1}, {"n": 1.0}) == ["$.n: 1 != 1.0"]
    assert rd.diff_paths({"n": True}, {"n": 1}) == ["$.n: true != 1"]
    assert rd.diff_paths({"a": 1}, {"b": 1}) == ["$.a: missing in B", "$.b: missing in A"]
    assert rd.diff_paths([1, 2], [1, 2, 3]) == ["$: length 2 != 3"]
    assert len(rd.diff_paths(list(range(50)), list(range(1, 51)), limit=3)) == 3


def test_unusable_input_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.jsonl"
    bad.write_text('{"trial_id": "t0"}\n[1]\n')
    assert rd.main([str(bad), str(bad)]) == 2
    assert capsys.readouterr().err == f"records_diff.py: error: {bad}:2: not a JSON object\n"
    assert rd.main([str(tmp_path / "none"), str(bad)]) == 2
