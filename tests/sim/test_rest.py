"""Waiting for the leaves to come to rest before a re-observation."""

from __future__ import annotations

import numpy as np

from agrilogic.sim.outcome import ExecConfig
from agrilogic.sim.rest import wait_for_rest


class _Data:
    def __init__(self, speeds: list[float]) -> None:
        self.time, self.speeds = 0.0, speeds
        self.qvel = np.array([speeds[0]])

    def step(self) -> None:
        self.time += 0.01
        k = min(int(round(self.time / 0.01)), len(self.speeds) - 1)
        self.qvel = np.array([self.speeds[k]])


def test_waits_until_the_leaves_are_calm_for_a_tenth_of_a_second() -> None:
    data = _Data([1.0] * 20 + [0.0] * 100)
    wait_for_rest(data.step, data, np.array([0]), ExecConfig())
    assert 0.29 < data.time < 0.32


def test_gives_up_after_the_timeout_and_returns_at_once_without_leaves() -> None:
    swinging = _Data([1.0] * 1000)
    wait_for_rest(swinging.step, swinging, np.array([0]), ExecConfig(rest_timeout_s=0.5))
    assert 0.49 < swinging.time < 0.52
    none = _Data([1.0])
    wait_for_rest(none.step, none, np.array([], dtype=int), ExecConfig())
    assert 0.09 < none.time < 0.12
