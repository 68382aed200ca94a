"""Motion errors are typed, rooted in AgrilogicError, and print on one line."""

from __future__ import annotations

from agrilogic.errors import AgrilogicError, BackendError, InputError
from motion.errors import (
    CameraError,
    DepthError,
    IKFailure,
    LimitViolation,
    MotionDependencyError,
    PlanningFailure,
    RobotModelError,
    unscreenable_code,
)


def test_hierarchy_and_one_line_messages() -> None:
    assert issubclass(CameraError, InputError) and issubclass(DepthError, InputError)
    assert issubclass(RobotModelError, BackendError)
    assert issubclass(IKFailure, AgrilogicError) and issubclass(PlanningFailure, AgrilogicError)
    err = CameraError("T_base_camera must be 4x4\nrow-major")
    assert err.one_line() == "scene.camera: T_base_camera must be 4x4 row-major"
    assert "pip install" in str(MotionDependencyError("ompl"))


def test_ik_failure_carries_its_diagnostics() -> None:
    lv = LimitViolation("right_arm_1", 0.4, -3.14, 0.017)
    exc = IKFailure("joint_limits", 0.012, 0.1, (lv,))
    assert exc.limits[0].joint == "right_arm_1" and "12.0 mm" in str(exc)
    assert PlanningFailure("timeout", 1.0).reason == "timeout"


def test_the_screening_error_kind_is_the_types_code_not_its_name() -> None:
    class Unreadable(DepthError):  # no "depth" in the name: the kind still comes from the type
        pass

    assert (CameraError.code, DepthError.code) == ("bad_camera", "bad_depth")
    assert unscreenable_code(Unreadable("no file")) == "bad_depth"
    assert unscreenable_code(CameraError("K is not 3x3")) == "bad_camera"
    assert unscreenable_code(InputError("scene", "other")) == "bad_camera"
