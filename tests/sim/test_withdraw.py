"""Taking a pushing arm back along its own paths (agrilogic/sim/withdraw.py); the whole loop with the
robot in MuJoCo is tests/sim/test_push_loop.py's withdraw test."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.sim.track import Trajectory
from agrilogic.sim.withdraw import TracedPath, withdraw


class Recorder:
    """Records what an executor would be asked to follow."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, Trajectory]] = []
        self.waited = 0.0

    def follow(self, side: str, traj: Trajectory,
               line: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float | None]:
        self.calls.append((side, traj))
        return 0.0, None

    def wait(self, seconds: float) -> None:
        self.waited += seconds


def _path(start: float, stop: float, n: int = 3) -> np.ndarray:
    return np.linspace([start] * 7, [stop] * 7, n)


def test_the_newest_path_goes_back_first_each_from_its_end_to_its_start() -> None:
    leg1, seg1 = TracedPath(_path(0.0, 0.4)), TracedPath(_path(0.4, 0.5, 6), 0.10)
    leg2, seg2 = TracedPath(_path(0.5, 0.3)), TracedPath(_path(0.3, 0.2, 6), 0.12)
    ex = Recorder()
    done = withdraw(ex, {"left": [leg1, seg1, leg2, seg2], "right": []}, {"right"}, ("left", "right"),
                    0.10, 1.0, 3.0, 0.25)
    assert done == ("left",) and ex.waited == pytest.approx(0.25)
    assert [side for side, _ in ex.calls] == ["left"] * 4
    for (_, traj), piece in zip(ex.calls, [seg2, leg2, seg1, leg1], strict=True):
        assert np.allclose(traj.waypoints[0], piece.waypoints[-1])
        assert np.allclose(traj.waypoints[-1], piece.waypoints[0])
    # a segment is timed along its line at the contact speed (agrilogic/sim/track.py along_line)
    assert ex.calls[0][1].duration_s >= 1.5 * 0.12 / 0.10 - 1e-9
    assert np.allclose(ex.calls[-1][1].waypoints[-1], 0.0)  # back at the joints it started from


def test_the_approaching_arm_and_an_arm_that_never_pushed_stay() -> None:
    ex = Recorder()
    trail = {"left": [TracedPath(_path(0.0, 0.4))], "right": [TracedPath(_path(0.0, -0.4))]}
    assert withdraw(ex, trail, {"left"}, ("left", "right"), 0.1, 1.0, 3.0, 0.25) == ("right",)
    assert [side for side, _ in ex.calls] == ["right"]
    assert withdraw(Recorder(), {"left": []}, set(), ("left", "right"), 0.1, 1.0, 3.0, 0.25) == ()
