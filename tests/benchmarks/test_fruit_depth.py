"""benchmarks/fruit_depth.py: fruit depth errors by visible fraction, on a hand-made collected frame."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import fruit_depth as fd  # noqa: E402


def _frame(folder: Path) -> None:
    """A fruit at 0.5 m (r = 15 px) two thirds behind a leaf at 0.45 m, and one in plain view at 0.6 m."""
    depth = np.full((100, 160), 1.0)
    vv, uu = np.mgrid[0:100, 0:160]
    depth[(uu + 0.5 - 60) ** 2 + (vv + 0.5 - 50) ** 2 <= 15 ** 2] = 0.5
    depth[42:90, 52:100] = 0.45
    depth[(uu + 0.5 - 135) ** 2 + (vv + 0.5 - 50) ** 2 <= 10 ** 2] = 0.6
    ys, xs = np.nonzero(np.isclose(depth, 0.5))
    hidden = [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)]
    objects = [{"id": 1, "class": "fruit", "bbox": hidden, "depth": 0.5, "visible_fraction": 0.34},
               {"id": 2, "class": "leaf", "bbox": [52, 42, 100, 90], "depth": 0.45, "visible_fraction": 1.0},
               {"id": 3, "class": "fruit", "bbox": [125, 40, 145, 60], "depth": 0.6, "visible_fraction": 1.0}]
    folder.mkdir(parents=True)
    (folder / "gt.json").write_text(json.dumps({"objects": objects}), encoding="utf-8")
    np.save(folder / "depth.npy", depth)


def test_the_hidden_fruit_is_placed_behind_the_leaf_and_the_visible_one_is_not_moved(tmp_path: Path) -> None:
    _frame(tmp_path / "data" / "t0000")
    rows = fd.errors([tmp_path / "data" / "t0000"])
    hidden, seen = rows[rows[:, 0] < 0.5][0], rows[rows[:, 0] >= 0.5][0]
    assert hidden[1] == pytest.approx(0.05) and hidden[2] == pytest.approx(0.0)  # 5 cm off -> on the fruit
    assert seen[1] == seen[2] == pytest.approx(0.0)
    text = fd.table(rows)
    assert "| 0.25–0.5 | 1 | 0.050 m | 0.000 m | 1 → 0 | 1 |" in text and "| 0–0.25 | 0 |" in text


def test_no_collected_frame_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        fd.main([str(tmp_path)])
    assert stop.value.code == 2 and "no collected frames" in capsys.readouterr().err


def test_a_broken_frame_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _frame(tmp_path / "data" / "t0000")
    (tmp_path / "data" / "t0000" / "gt.json").write_text('{"objects": [{"class": "fruit"}]}', encoding="utf-8")
    assert fd.main([str(tmp_path / "data")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unreadable collected frame" in err
