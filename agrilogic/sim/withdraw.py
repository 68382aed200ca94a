"""Taking a pushing arm back before an uncleared approach (``--at-max-pushes withdraw``, docs/sim.md).

A tool that holds a leaf after a push that did not clear the view keeps the approaching gripper from
brushing that leaf aside. Under ``withdraw`` the closed loop (agrilogic/sim/push_loop.py) first takes
every arm that pushed, and does not approach next, back along its own executed paths: each straight
segment back along its line at the contact speed, each leg back through its screened joint waypoints,
newest first, with the leaves in contact as on the way in. The arm ends at the joints it started from;
no new path is planned, so nothing moves that the gate did not screen (in the other direction).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agrilogic.sim.track import Trajectory, along_line, stop_at_waypoints


@dataclass(frozen=True)
class TracedPath:
    """One executed joint path of a pushing arm [rad]: a leg (``length_m`` None) or a push's straight
    segment of ``length_m`` [m] (its joint samples at equal spacing along the line)."""

    waypoints: np.ndarray
    length_m: float | None = None

    def reversed_trajectory(self, contact_speed_m_s: float, joint_speed_rad_s: float,
                            joint_accel_rad_s2: float) -> Trajectory:
        """The same path from its end to its start, timed as on the way in."""
        back = np.asarray(self.waypoints, dtype=np.float64)[::-1]
        if self.length_m is None:
            return stop_at_waypoints(back, joint_speed_rad_s, joint_accel_rad_s2)
        return along_line(back, self.length_m, contact_speed_m_s, joint_speed_rad_s, joint_accel_rad_s2)


class Follower(Protocol):
    """What withdrawing needs of the executor (agrilogic/sim/robot_servo.py ``RobotServo``)."""

    def follow(self, side: str, traj: Trajectory,
               line: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float | None]: ...

    def wait(self, seconds: float) -> None: ...


def withdraw(ex: Follower, trail: Mapping[str, Sequence[TracedPath]], approaching: Collection[str],
             sides: Sequence[str], contact_speed_m_s: float, joint_speed_rad_s: float,
             joint_accel_rad_s2: float, settle_s: float) -> tuple[str, ...]:
    """Retrace ``trail[side]`` newest first for every side in ``sides`` that has one and is not in
    ``approaching``; returns the sides withdrawn, in ``sides`` order."""
    done = []
    for side in sides:
        if side in approaching or not trail.get(side):
            continue
        for piece in reversed(trail[side]):
            ex.follow(side, piece.reversed_trajectory(contact_speed_m_s, joint_speed_rad_s, joint_accel_rad_s2))
        ex.wait(settle_s)
        done.append(side)
    return tuple(done)
