"""benchmarks/sgg_redetect.py: the input size, the frames it reads and its refusals."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import sgg_redetect as rd  # noqa: E402


def _model(lo: int = 360, hi: int = 640) -> SimpleNamespace:
    return SimpleNamespace(detector=SimpleNamespace(transform=SimpleNamespace(min_size=(lo,), max_size=hi)))


def test_the_input_size_is_set_where_given_and_kept_otherwise() -> None:
    m = _model()
    assert rd.set_input_size(m, None, None) == (360, 640)
    assert rd.set_input_size(m, 450, 800) == (450, 800)
    assert m.detector.transform.min_size == (450,) and m.detector.transform.max_size == 800
    assert rd.set_input_size(m, 400, None) == (400, 800)


@pytest.mark.parametrize(("lo", "hi"), [(0, 640), (700, 640), (360, -1)])
def test_an_impossible_input_size_is_refused(lo: int, hi: int) -> None:
    with pytest.raises(ValueError, match="min-size"):
        rd.set_input_size(_model(), lo, hi)


def test_only_complete_collected_frames_are_read(tmp_path: Path) -> None:
    for name, files in (("t0000", (*rd.FRAME_FILES, "raw.npz")), ("t0001", ("rgb.png", "raw.npz")),
                        ("t0002", rd.FRAME_FILES)):
        (tmp_path / name).mkdir()
        for f in files:
            (tmp_path / name / f).write_bytes(b"")
    assert [p.name for p in rd.frames(tmp_path)] == ["t0000"]


def test_no_frames_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert rd.main([str(tmp_path / "absent"), str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no collected frames" in err
    assert not (tmp_path / "out").exists()
