"""perception.model.backbones: one list of backbone names, the one the detector builds from."""

from __future__ import annotations

import pytest

from perception.model.backbones import BACKBONES


def test_the_names_are_the_detectors_and_the_cpu_default_first() -> None:
    assert BACKBONES[0] == "efficientnet_lite0"
    assert len(set(BACKBONES)) == len(BACKBONES)
    detector = pytest.importorskip("perception.model.detector")
    assert detector.BACKBONES is BACKBONES
