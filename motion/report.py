"""The feasibility gate's verdict, :class:`FeasibilityReport`, and its JSON and text forms.

The JSON is versioned (``format``) and deterministic for a fixed seed except for the
``timings_ms`` blocks. Floats are rounded to 6 decimals (µm, µrad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from agrilogic.violation import Violation
from motion.screening import ActionResult

FORMAT = "agrilogic.motion.report/1"


@dataclass(frozen=True)
class FeasibilityReport:
    """The gate's verdict on one plan: per-action results and all violations."""

    scene_id: str | None
    robot_name: str
    robot_source: str
    seed: int
    camera_source: str
    actions: tuple[ActionResult, ...]
    violations: tuple[Violation, ...]
    total_ms: float
    primary_side: str = "right"  # the physical arm (right/left) that played ``primary``
    mirrored: bool = False  # the roles were swapped: the configured ones failed, or (ranked) to push with the other arm

    @property
    def sides(self) -> dict[str, str]:
        """Plan arm -> physical side: {"primary": ..., "secondary": ...}."""
        other = "left" if self.primary_side == "right" else "right"
        return {"primary": self.primary_side, "secondary": other}

    @property
    def feasible(self) -> bool:
        """True when no violation of severity ``error`` was found."""
        return not any(v.is_error for v in self.violations)

    def to_json(self) -> dict[str, object]:
        return report_json(self)

    def to_text(self) -> str:
        return report_text(self)


def _r(values: ArrayLike) -> object:
    return np.round(np.asarray(values, dtype=np.float64), 6).tolist()


def action_json(a: ActionResult) -> dict[str, object]:
    """One action's result: goals with joint solutions, path, push segment, timings."""
    out: dict[str, object] = {
        "step": a.step, "primitive": a.primitive, "arm": a.arm, "side": a.side,
        "object_id": a.object_id, "feasible": a.feasible,
        "goals": [{"label": g.label, **g.goal.pose.to_json(),
                   "q_arm_rad": None if g.q_arm_rad is None else _r(g.q_arm_rad)}
                  for g in a.goals],
    }
    if a.path is not None:
        out["path"] = {"planner": a.path.planner, "waypoints_rad": _r(a.path.waypoints),
                       "length_rad": round(a.path.length_rad, 6),
                       "dense_checks": a.path.dense_checks}
    if a.segment is not None:
        out["push_segment"] = {"waypoints_rad": _r(a.segment.waypoints),
                               "length_m": round(a.segment.length_m, 6)}
    if a.primitive == "push" and a.push_candidate is not None:
        out["push"] = {"direction": a.push_candidate, "candidates_tried": a.push_candidates_tried,
                       "predicted_clearance": a.predicted_clearance,
                       "length_m": a.push_length_m, "hold_axis_m": a.hold_axis_m}
    if a.orientation is not None:  # camera = R_EE^B of Eq. (26); else a tilt (motion/tilt.py)
        out["orientation"] = a.orientation
    out["violations"] = [v.to_json() for v in a.violations]
    out["timings_ms"] = {k: round(v, 3) for k, v in a.timings_ms}
    return out


def report_json(report: FeasibilityReport) -> dict[str, object]:
    """The whole report as a JSON-ready dict."""
    return {
        "format": FORMAT,
        "scene_id": report.scene_id,
        "feasible": report.feasible,
        "robot": {"name": report.robot_name, "source": report.robot_source},
        "seed": report.seed,
        "camera_source": report.camera_source,
        "arms": {**report.sides, "mirrored": report.mirrored},
        "violations": [v.to_json() for v in report.violations],
        "actions": [action_json(a) for a in report.actions],
        "timings_ms": {"total": round(report.total_ms, 3)},
    }


def _p(values: ArrayLike) -> str:
    return "(" + ", ".join(f"{x:+.3f}" for x in np.asarray(values)) + ")"


def report_text(report: FeasibilityReport) -> str:
    """A human-readable summary: one block per action, violations last."""
    verdict = "FEASIBLE" if report.feasible else "INFEASIBLE"
    lines = [f"motion feasibility: {verdict}  (scene {report.scene_id or '-'}, robot "
             f"{report.robot_source}, seed {report.seed}, camera {report.camera_source}, "
             f"{report.total_ms:.1f} ms)"]
    if report.mirrored:
        lines.append(f"  arm roles mirrored: primary = {report.sides['primary']}, "
                     f"secondary = {report.sides['secondary']}")
    if not report.actions:
        lines.append("  no actions to screen")
    for a in report.actions:
        timings = dict(a.timings_ms)
        state = "ok" if a.feasible else "FAILED"
        lines.append(f"  step {a.step} {a.primitive} {a.arm} ({a.side} arm) object "
                     f"{a.object_id}: {state}  [{timings.get('total_ms', 0.0):.1f} ms]")
        if a.orientation not in (None, "camera"):  # a tilt of R_EE^B (motion/tilt.py)
            axis = _p(a.goals[-1].goal.pose.R[:, 2]) if a.goals else "-"
            lines.append(f"    tool orientation {a.orientation} (the camera-facing one of Eq. 26 "
                         f"is infeasible): tool axis {axis}")
        for g in a.goals:
            q = "no solution" if g.q_arm_rad is None else "q = " + _p(g.q_arm_rad)
            lines.append(f"    {g.label:16s} p_base = {_p(g.goal.pose.p)} m  {q}")
        if a.path is not None:
            lines.append(f"    path ({a.path.planner}): {len(a.path.waypoints)} waypoints, "
                         f"{a.path.length_rad:.3f} rad, {a.path.dense_checks} dense checks")
        if a.segment is not None:
            lines.append(f"    push segment: {a.segment.length_m:.3f} m, "
                         f"{len(a.segment.waypoints)} samples, direction {a.push_candidate}")
    for v in report.violations:
        lines.append(f"  {v.severity} {v.code}: {v.message}  [{v.rule}]")
    return "\n".join(lines)
