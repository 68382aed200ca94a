"""Rendering: D435i-like intrinsics, metric depth, instance ids, extrinsics (Eqs. 24-25)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.sim.fixtures import HAND_FRUIT_B, hand_scene
from agrilogic.sim.mjcf import compile_scene
from agrilogic.sim.render import Intrinsics, SceneRenderer, check_resolution


def test_intrinsics_follow_the_vertical_field_of_view() -> None:
    k = Intrinsics.d435i(1280, 720)
    assert k.fx == k.fy and abs(k.fy - 360 / math.tan(math.radians(42.5) / 2)) < 1e-9
    assert 65 < math.degrees(2 * math.atan(640 / k.fx)) < 72  # ~69 deg horizontal
    half = Intrinsics.d435i(640, 360)
    assert abs(half.fx - k.fx / 2) < 1e-9


def test_depth_is_metric_and_back_projection_lands_on_the_object() -> None:
    scene = compile_scene(hand_scene("none"), 320, 180)
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    with SceneRenderer(scene) as r:
        obs = r.observe(data)
    assert obs.rgb.shape == (180, 320, 3) and obs.depth_m.shape == (180, 320)
    vs, us = np.nonzero(obs.instance == 3)
    assert len(us) > 50
    i = int(np.argmin(obs.depth_m[vs, us]))
    p_c = obs.intrinsics.back_project(float(us[i]), float(vs[i]), float(obs.depth_m[vs[i], us[i]]))
    p_b = obs.T_base_camera[:3, :3] @ p_c + obs.T_base_camera[:3, 3]
    assert abs(np.linalg.norm(p_b - HAND_FRUIT_B) - 0.03) < 0.004


def test_bad_resolution_is_an_input_error() -> None:
    with pytest.raises(InputError):
        check_resolution(8, 8)
