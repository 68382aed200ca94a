"""A campaign's progress line: without tqdm, one plain line per finished trial with running metrics."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.campaign.progress import Progress  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402


def test_progress_without_tqdm_prints_running_metrics(monkeypatch: pytest.MonkeyPatch, serial: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    import builtins

    real = builtins.__import__

    def no_tqdm(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "tqdm":
            raise ImportError("no tqdm")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    bar = Progress(6, 0, stream=sys.stdout)
    bar.update(TrialLog(serial / LOG_NAME).records()[:2])
    bar.close()
    out = capsys.readouterr().out
    assert "[2/6]" in out and "rules DA" in out and "asp DA" in out and "ASR" in out
