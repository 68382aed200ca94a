"""The campaign log written: durable appends and the repair of a torn or damaged last line."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog


def test_torn_last_line_is_repaired(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append({"trial_id": "a", "config": {"pair": "t0000", "label": "rules"}})
    log.append({"trial_id": "b", "config": {"pair": "t0001", "label": "rules"}})
    with open(log.path, "ab") as fh:
        fh.write(b'{"trial_id": "c", "conf')
    assert log.repair() == len(b'{"trial_id": "c", "conf')
    assert log.keys() == {("t0000", "rules"), ("t0001", "rules")}
    assert log.path.read_bytes().endswith(b"}\n") and log.repair() == 0
    with open(log.path, "ab") as fh:  # a damaged complete last line is dropped too
        fh.write(b"{not json}\n")
    log.repair()
    assert len(log.records()) == 2
    text = log.path.read_text()
    log.path.write_text("{broken\n" + text)  # damage in the middle is not silently dropped
    with pytest.raises(InputError, match=":1"):
        log.repair()
