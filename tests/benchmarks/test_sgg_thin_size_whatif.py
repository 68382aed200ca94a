"""benchmarks/sgg_thin_size_whatif.py: the size-key variant of the packaged rules, the diameter
estimate and the refusals."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import sgg_thin_size_whatif as ts  # noqa: E402


def _cluster() -> dict[str, Any]:
    """Three unripe fruits linked through near: fruit 1 has the smallest box, fruit 3 the smallest diameter."""
    boxes = {1: [100, 100, 110, 108], 2: [120, 100, 150, 130], 3: [160, 100, 184, 124]}
    objects = [{"id": i, "class": "fruit", "bbox": b, "attributes": ["green"]} for i, b in boxes.items()]
    near = [{"subject": a, "predicate": "near", "object": b} for a, b in ((1, 2), (2, 3))]
    return {"scene_id": "cluster", "objects": objects, "relations": near}


def test_the_packaged_rules_thin_the_smallest_box_and_the_variant_the_smallest_fruit(tmp_path: Path) -> None:
    scene = _cluster()
    area = ts.decide(scene, 1_000_000, 0.0, None, tmp_path)
    assert area == {"rules": ("thin", 1, False), "asp": ("thin", 1, False)}
    size = ts.decide(scene, 1_000_000, 0.0, {1: 52_000, 2: 44_000, 3: 38_000}, tmp_path)
    assert size == {"rules": ("thin", 3, False), "asp": ("thin", 3, False)}
    again = ts.decide(scene, 1_000_000, 0.0, {1: 30_000, 2: 44_000, 3: 38_000}, tmp_path)  # files rewritten per call
    assert again["rules"][1] == again["asp"][1] == 1


def test_the_variant_files_replace_one_line_and_start_with_the_facts(tmp_path: Path) -> None:
    items = ts.variant_files(tmp_path, {7: 41_000})
    assert sorted(i.split("=")[0] for i in items) == ["baseline.lp", "planner.lp"]
    for item in items:
        text = Path(item.split("=", 1)[1]).read_text(encoding="utf-8")
        assert "thin_size_um(7,41000)." in text.split("#program")[0]
        assert text.count("thin_size_um(I, A)") == 1


def test_the_diameter_is_the_longer_box_side_at_the_objects_depth() -> None:
    obj = {"bbox": [10.0, 20.0, 40.0, 35.0], "depth": 0.6}
    assert ts.estimated_diameter_um(obj, 600.0) == 30_000  # 30 px at 0.6 m, f_x 600 px


@pytest.mark.parametrize("text", ["", "5", "a:b", "9:3", "3:3", "-1:4", "1:2:3"])
def test_a_bad_seed_range_is_one_line_and_exit_2(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert ts.main([f"--seeds={text}"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--seeds" in err


def test_a_negative_relation_budget_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert ts.main(["--seeds", "1:2", "--k-rel=-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--k-rel" in err
