"""trial_spec: perception specs, checkpoint resolution and the timing fields of a record."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial_spec import parse_perception, resolve_checkpoint, strip_timing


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


def test_strip_timing_keeps_simulated_time() -> None:
    rec = {"timing": {"total_s": 1}, "execution": {"exec_time_s": 2.0},
           "attempts": [{"latency_s": 0.1, "generation_s": 0.1, "raw": "x"}]}
    assert strip_timing(rec) == {"execution": {"exec_time_s": 2.0}, "attempts": [{"raw": "x"}]}

