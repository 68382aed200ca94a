"""benchmarks/pipeline_sweep.py: the pure parts (alternation, the table) and one measured process."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import pipeline_sweep as ps  # noqa: E402
import tree_env  # noqa: E402


def _side(label: str, tmp_path: Path) -> ps.Side:
    return ps.Side(label, tmp_path, {}, tmp_path)


def test_runs_alternate_a_b_a_b(tmp_path: Path) -> None:
    a, b = _side("A", tmp_path), _side("B", tmp_path)
    assert [(i, s.label) for i, s in ps.alternate([a, b], 3)] == [(0, "A"), (0, "B"), (1, "A"), (1, "B"),
                                                                 (2, "A"), (2, "B")]


def test_table_has_medians_and_b_over_a() -> None:
    text = ps.table([("start-up [s]", [0.2, 0.3, 0.25], [0.1, 0.5, 0.125], "{:.3f}"),
                     ("rss [MiB]", [0.0], [300.4], "{:.0f}")], ("A `abc`", "B `def`"))
    lines = text.splitlines()
    assert lines[0] == "| measure | A `abc` | B `def` | B / A | runs |"
    assert lines[2] == "| start-up [s] | 0.250 | 0.125 | 0.50 | 3+3 |"
    assert lines[3] == "| rss [MiB] | 0 | 300 | - | 1+1 |"


def test_measure_gives_wall_peak_memory_and_exit_code(tmp_path: Path) -> None:
    code = "import sys, time; b = bytearray(200 * 1024 * 1024); time.sleep(0.2); sys.exit(3)"
    s = ps.measure([sys.executable, "-c", code], dict(os.environ), tmp_path, timeout_s=60)
    assert s.returncode == 3
    assert s.wall_s >= 0.2
    assert s.peak_rss_kib >= 200 * 1024


def test_measure_kills_past_the_limit(tmp_path: Path) -> None:
    s = ps.measure([sys.executable, "-c", "import time; time.sleep(30)"], dict(os.environ), tmp_path, timeout_s=0.5)
    assert s.returncode < 0 and s.wall_s < 20


def test_a_non_empty_out_folder_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "A0").mkdir()
    with pytest.raises(SystemExit) as exc:
        ps.main(["--a", ".", "--b", ".", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "not empty" in capsys.readouterr().err


def test_in_process_check_times_the_projects_verifier(tmp_path: Path) -> None:
    root = Path(__file__).resolve().parents[2]
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    (cwd / "examples").symlink_to(root / "examples")
    side = ps.Side("A", root, tree_env.tree_env(root, tree_env.write_boot(tmp_path / "boot")), cwd)
    got = ps._inproc(sys.executable, [side], repeats=1, calls=2, timeout_s=300, scratch=tmp_path)
    assert list(got) == ["A"] and len(got["A"]) == 1 and 0 < got["A"][0] < 60
