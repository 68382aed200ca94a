"""agrilogic.eval.trial.spec: perception specs and checkpoint resolution."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import parse_perception, resolve_checkpoint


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
    assert "\n" not in line and "no model folder at this path" in line
    with pytest.raises(InputError) as exc:  # a bare name: no shipped model, no training run of that name
        resolve_checkpoint("no-such-model-name-here")
    line = exc.value.one_line()
    assert "\n" not in line and "no model folder" in line and "agrilogic sgg train" in line
    (tmp_path / "m").mkdir()
    with pytest.raises(InputError, match="config.json"):
        resolve_checkpoint(str(tmp_path / "m"))


def test_tau_det_defaults_to_the_models_operating_point_under_sgg_else_table_1(tmp_path: Path) -> None:
    from agrilogic.eval.trial.spec import default_tau_det
    from perception.digest import write_digest
    from perception.shipped import DEFAULT_MODEL, SHIPPED_DIR, operating_tau_det

    assert default_tau_det("gt") == default_tau_det("noise:paper_sgdet") == 0.05
    shipped = operating_tau_det(SHIPPED_DIR / DEFAULT_MODEL)
    assert shipped is not None and default_tau_det("sgg") == default_tau_det(f"sgg:{DEFAULT_MODEL}") == shipped
    plain = tmp_path / "plain"  # a training run names no operating point: Table 1's
    plain.mkdir()
    (plain / "config.json").write_text('{"train": {}}')
    (plain / "checkpoint.pt").write_bytes(b"")
    write_digest(plain)  # a folder given by path is checked against its digest.json
    assert default_tau_det(f"sgg:{plain}") == 0.05
    (plain / "config.json").write_text('{"train": {}, "operating_point": {"tau_det": 0.3}}')
    write_digest(plain)
    assert default_tau_det(f"sgg:{plain}") == 0.3
