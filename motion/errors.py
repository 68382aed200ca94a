"""Typed errors of the motion layer, rooted in :class:`agrilogic.errors.AgrilogicError`.

Input problems (a camera or depth source that cannot be used at all) are
:class:`~agrilogic.errors.InputError` subclasses, so the CLI prints them as one line.
Solver failures (IK, planning) carry their diagnostics; the feasibility gate turns
them into ``feasibility`` violations instead of letting them escape.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from agrilogic.errors import AgrilogicError, BackendError, InputError


class CameraError(InputError):
    """The scene's ``camera`` block is malformed (shape, type or value of K or T_base_camera)."""

    #: The feasibility violation code of a screening this error stops (:func:`unscreenable_code`).
    code: ClassVar[str] = "bad_camera"

    def __init__(self, problem: str, where: str = "scene.camera") -> None:
        super().__init__(where, problem)


class DepthError(InputError):
    """A depth source is malformed or unreadable (depth image file, non-numeric depth)."""

    code: ClassVar[str] = "bad_depth"

    def __init__(self, problem: str, where: str = "scene") -> None:
        super().__init__(where, problem)


def unscreenable_code(exc: AgrilogicError) -> str:
    """The violation code of an error that stops the screening of a whole scene: the error's own
    ``code`` (``bad_camera`` / ``bad_depth``), ``bad_camera`` for any other."""
    return exc.code if isinstance(exc, CameraError | DepthError) else CameraError.code


class RobotModelError(BackendError):
    """The robot model could not be resolved or loaded (names the source and the reason)."""

    def __init__(self, source: str, problem: str) -> None:
        self.source = source
        self.problem = problem
        super().__init__(f"robot model {source}: {problem}")


class MotionDependencyError(BackendError):
    """An optional motion dependency (pinocchio, coal, ompl) is missing."""

    def __init__(self, module: str) -> None:
        self.module = module
        super().__init__(
            f"the motion layer needs {module!r}; install it with: pip install 'agrilogic[motion]'"
        )


@dataclass(frozen=True)
class LimitViolation:
    """One joint outside its bounds in an unconstrained IK solution [rad]."""

    joint: str
    value_rad: float
    lower_rad: float
    upper_rad: float


class IKFailure(AgrilogicError):
    """Eq. (29) has no solution within the joint limits.

    Attributes:
        reason: ``unreachable`` (no solution even ignoring limits), ``joint_limits``
            (a solution exists only outside the bounds; see ``limits``) or ``rejected``
            (every solution found was refused by the caller, e.g. in collision).
        position_error_m: best residual position error [m].
        rotation_error_rad: best residual orientation error [rad].
        limits: the joints an unconstrained solution puts outside their bounds.
        q_rejected: for ``rejected``, the first refused configuration [rad].
    """

    def __init__(
        self,
        reason: str,
        position_error_m: float,
        rotation_error_rad: float,
        limits: tuple[LimitViolation, ...] = (),
        q_rejected: object = None,
    ) -> None:
        self.reason = reason
        self.q_rejected = q_rejected
        self.position_error_m = position_error_m
        self.rotation_error_rad = rotation_error_rad
        self.limits = limits
        super().__init__(
            f"IK {reason}: residual {position_error_m * 1000:.1f} mm / "
            f"{rotation_error_rad:.3f} rad"
        )


class PlanningFailure(AgrilogicError):
    """No collision-free motion was found.

    Attributes:
        reason: ``start_in_collision``, ``goal_in_collision``, ``timeout`` (OMPL found
            nothing in time), ``dense_recheck`` (every simplified path failed the dense
            re-check), ``discontinuous`` or ``collision`` (a straight push segment).
        time_s: time spent [s].
        q_blocked: a configuration that is not free, when there is one [rad].
    """

    def __init__(self, reason: str, time_s: float, q_blocked: object = None) -> None:
        self.reason = reason
        self.time_s = time_s
        self.q_blocked = q_blocked
        super().__init__(f"no path ({reason}) after {time_s:.3f} s")
