"""The closed loop's settings and records (agrilogic/sim/loop_records.py)."""

from __future__ import annotations

import pytest

from agrilogic.errors import InputError
from agrilogic.plan import Action, Plan
from agrilogic.sim.access import AccessCheck
from agrilogic.sim.aim import Aim
from agrilogic.sim.loop_records import (
    AT_MAX_PUSHES,
    DEFAULT_MAX_PUSHES,
    LoopConfig,
    LoopResult,
    PushRecord,
    Seen,
    aim_for,
    push_direction_for,
    revision_json,
)


def _push(**kw: object) -> PushRecord:
    base: dict[str, object] = dict(index=0, object_id=4, side="left", direction="away", orientation="camera",
                                   predicted_clearance=0.5, contact_steps=3, contact_path_steps=0, contact_peak_n=0.25,
                                   occluder_displacement_m=0.031, visible_fraction_before=0.2,
                                   visible_fraction_after=0.6, access_before=AccessCheck(9, 9, 0),
                                   access_after=AccessCheck(9, 0, 0), revision=0)
    base.update(kw)
    return PushRecord(**base)  # type: ignore[arg-type]


def test_the_defaults_are_the_single_shot_protocol() -> None:
    cfg = LoopConfig()
    assert (cfg.protocol, cfg.max_pushes, cfg.at_max_pushes, cfg.aim) == ("single", DEFAULT_MAX_PUSHES, "stop", "none")
    assert AT_MAX_PUSHES == ("stop", "approach", "withdraw")


def test_a_push_record_says_what_the_push_did() -> None:
    out = _push().to_json()
    assert out["contact_occluder"] is True and out["contact_occluder_path"] is False
    assert out["access_rays_blocked_before"] == 9 and out["access_rays_blocked_after"] == 0
    assert out["clear_after"] is True and "seen" not in out
    robot = _push(seen=Seen(False, (4,), None, {"clear": False}))
    assert robot.verdict_clear is False and robot.clear_after is True and robot.to_json()["seen"] == {"clear": False}


def test_the_loop_record_keeps_old_fields_unless_an_option_is_used() -> None:
    res = LoopResult(observations=2, extra_time_s=1.23456, end="clear")
    plain = res.loop_json(LoopConfig("closed"))
    assert plain == {"protocol": "closed", "max_pushes": 3, "observations": 2, "revisions": [],
                     "extra_time_s": 1.235, "end": "clear"}
    res.aims.append(Aim("no_push", "camera", 3, (("camera", 3), ("tilt15_below", 0)), ("tilt15_below",),
                        "tilt15_below", "right", None, 1.0))
    res.withdrawn = ("left",)
    out = res.loop_json(LoopConfig("closed", at_max_pushes="withdraw", aim="access"))
    assert out["withdrawn"] == ["left"] and out["approached_uncleared"] is False
    assert out["aim"] == "access" and out["aims"][0]["chosen"] == "tilt15_below"  # type: ignore[index]


def test_a_revision_is_written_without_evidence() -> None:
    plan = Plan("harvest", 3, True, (Action("push", "secondary", 4), Action("approach", "primary", 3)))
    out = revision_json(plan)
    assert "evidence" not in out and [a["primitive"] for a in out["actions"]] == ["push", "approach"]


def test_aim_only_under_the_closed_loop_and_the_simulators_look() -> None:
    assert aim_for("closed", None) == "access" and aim_for("single", None) == "none"
    assert aim_for("closed", "none") == "none"
    with pytest.raises(InputError, match="--loop closed"):
        aim_for("single", "access")
    assert aim_for("closed", None, look="robot") == "none"
    with pytest.raises(InputError, match="perception"):
        aim_for("closed", "access", look="robot")


def test_the_push_direction_defaults_to_the_protocols() -> None:
    assert push_direction_for("closed", None) == "ranked" and push_direction_for("single", None) == "clearing"
