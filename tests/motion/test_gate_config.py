"""motion/gate_config.py: the gate's settings and their paper defaults."""

from __future__ import annotations

import pytest

from motion import feasibility
from motion.collision import SAFETY_MARGIN_M
from motion.gate_config import MotionGateConfig
from motion.primitives import ALPHA_M, DELTA_APP_M, PRECONTACT_M


def test_defaults_are_the_papers() -> None:
    cfg = MotionGateConfig()
    assert (cfg.delta_app_m, cfg.default_displacement_m, cfg.precontact_m) == (DELTA_APP_M, ALPHA_M, PRECONTACT_M)
    assert cfg.safety_margin_m == SAFETY_MARGIN_M
    assert cfg.push_direction == "clearing" and cfg.mirror_roles and cfg.sweep_from_view_ray
    assert cfg.tool_tilts_deg == (15.0, 30.0)  # beyond the paper; () is its fixed orientation


def test_an_unknown_push_direction_is_refused() -> None:
    with pytest.raises(ValueError, match="push_direction must be one of"):
        MotionGateConfig(push_direction="sideways")
    assert MotionGateConfig(push_direction="paper").push_direction == "paper"


def test_the_gate_module_re_exports_it() -> None:
    assert feasibility.MotionGateConfig is MotionGateConfig


def test_approach_orientations_are_names_of_motion_tilt() -> None:
    assert MotionGateConfig().approach_orientations == ()  # the gate's own order (tool_tilts_deg)
    cfg = MotionGateConfig(approach_orientations=("tilt15_below", "camera"))
    assert cfg.approach_orientations == ("tilt15_below", "camera")
    with pytest.raises(ValueError, match="no tool orientation named 'tilt15_sideways'"):
        MotionGateConfig(approach_orientations=("tilt15_sideways",))
