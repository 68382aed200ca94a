"""Time-parameterised joint trajectories for the arms' position servos.

Two shapes, both with a bounded joint velocity and zero velocity at the ends:

* :func:`stop_at_waypoints` — a joint path from the motion layer (OMPL/direct): every
  leg of the polyline gets the cubic time scaling s(τ) = 3τ² − 2τ³, which stops at each
  waypoint, so the arm stays on the straight joint-space legs the gate checked. A leg
  whose largest joint change is Δ lasts T = max(1.5 Δ / v_max, √(6 Δ / a_max)), so no
  joint exceeds v_max (the cubic's peak speed is 1.5 Δ/T) or a_max (6 Δ/T²).
* :func:`along_line` — the straight push: the gate's joint samples at equal Cartesian
  spacing, traversed with one cubic scaling of the Cartesian arc length, so the TCP
  runs along the line without stopping at each sample, peaking at ``v_line`` [m/s]
  unless a joint would exceed v_max (then slower).

Joint values in rad, times in s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """Piecewise-linear waypoints traversed with cubic time scaling.

    ``knots[i]`` is waypoint i's path parameter; ``legs`` lists (t0, t1, k0, k1): between
    t0 and t1 the parameter moves from knots[k0] to knots[k1] with s(τ) = 3τ² − 2τ³.
    """

    waypoints: np.ndarray  # (n, dof)
    knots: np.ndarray  # (n,), increasing
    legs: tuple[tuple[float, float, int, int], ...]

    @property
    def duration_s(self) -> float:
        return self.legs[-1][1] if self.legs else 0.0

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Reference position and velocity at time ``t`` (clamped to the ends)."""
        wp, kn = self.waypoints, self.knots
        if not self.legs or t <= 0.0:
            return wp[0].copy(), np.zeros(wp.shape[1])
        if t >= self.duration_s:
            return wp[-1].copy(), np.zeros(wp.shape[1])
        t0, t1, k0, k1 = next(leg for leg in self.legs if t < leg[1])
        tau = (t - t0) / (t1 - t0)
        s = kn[k0] + (kn[k1] - kn[k0]) * (3 * tau**2 - 2 * tau**3)
        s_dot = (kn[k1] - kn[k0]) * 6 * tau * (1 - tau) / (t1 - t0)
        i = int(np.clip(np.searchsorted(kn, s, side="right") - 1, 0, len(kn) - 2))
        ds = kn[i + 1] - kn[i]
        slope = (wp[i + 1] - wp[i]) / ds if ds > 0 else np.zeros(wp.shape[1])
        return wp[i] + slope * (s - kn[i]), slope * s_dot


def _duration(delta: float, v_max: float, a_max: float) -> float:
    return max(1.5 * delta / v_max, float(np.sqrt(6.0 * delta / a_max)), 1e-3)


def stop_at_waypoints(waypoints: np.ndarray, v_max: float, a_max: float) -> Trajectory:
    """Each leg of the joint polyline with its own cubic scaling (stops at waypoints)."""
    wp = np.asarray(waypoints, dtype=float)
    keep = [0] + [i for i in range(1, len(wp)) if np.max(np.abs(wp[i] - wp[i - 1])) > 1e-9]
    wp = wp[keep]
    knots = np.arange(len(wp), dtype=float)
    legs, t = [], 0.0
    for i in range(len(wp) - 1):
        dt = _duration(float(np.max(np.abs(wp[i + 1] - wp[i]))), v_max, a_max)
        legs.append((t, t + dt, i, i + 1))
        t += dt
    return Trajectory(wp, knots, tuple(legs))


def along_line(samples: np.ndarray, length_m: float, v_line: float, v_max: float,
               a_max: float) -> Trajectory:
    """Joint samples at equal spacing on a ``length_m`` line, one cubic scaling overall."""
    wp = np.asarray(samples, dtype=float)
    if len(wp) < 2 or length_m <= 0:
        return Trajectory(wp[:1], np.zeros(1), ())
    knots = np.linspace(0.0, length_m, len(wp))
    ratio = float(np.max(np.abs(np.diff(wp, axis=0)) / np.diff(knots)[:, None]))  # rad/m
    duration = max(1.5 * length_m / v_line, 1.5 * length_m * ratio / v_max,
                   float(np.sqrt(6.0 * length_m * max(ratio, 1e-9) / a_max)))
    return Trajectory(wp, knots, ((0.0, duration, 0, len(wp) - 1),))
