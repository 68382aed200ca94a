"""Rendering: D435i-like intrinsics, metric depth, instance ids, extrinsics (Eqs. 24-25)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hand_canopy import HAND_FRUIT_B, hand_scene  # registered by tests/conftest.py

from agrilogic.errors import InputError
from agrilogic.sim.mjcf import compile_scene
from agrilogic.sim.render import SceneRenderer, check_resolution, d435i_intrinsics, project
from motion.camera import back_project


def test_intrinsics_follow_the_vertical_field_of_view() -> None:
    k = d435i_intrinsics(1280, 720)
    assert k.fx == k.fy and abs(k.fy - 360 / math.tan(math.radians(42.5) / 2)) < 1e-9
    assert 65 < math.degrees(2 * math.atan(640 / k.fx)) < 72  # ~69 deg horizontal
    half = d435i_intrinsics(640, 360)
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
    p_c = back_project(float(us[i]), float(vs[i]), float(obs.depth_m[vs[i], us[i]]), obs.intrinsics)
    p_b = obs.T_base_camera[:3, :3] @ p_c + obs.T_base_camera[:3, 3]
    assert abs(np.linalg.norm(p_b - HAND_FRUIT_B) - 0.03) < 0.004


def test_bad_resolution_is_an_input_error() -> None:
    with pytest.raises(InputError):
        check_resolution(8, 8)


def test_project_inverts_back_projection() -> None:
    k = d435i_intrinsics(320, 180)
    pts = np.array([back_project(u, v, d, k) for u, v, d in ((10.0, 20.0, 0.5), (160.0, 90.0, 1.2), (300.5, 5.0, 2.0))])
    assert np.allclose(project(k, pts), [[10.0, 20.0], [160.0, 90.0], [300.5, 5.0]])


def test_the_model_can_be_loaded_after_a_frame_was_rendered() -> None:
    # triton (under torchvision) imported after Mesa's EGL context ends the process (SIGSEGV) unless
    # the renderer loaded it first: a campaign renders, then perceives with the scene-graph model
    pytest.importorskip("torchvision")
    code = ("from hand_canopy import hand_scene\n"
            "import mujoco\n"
            "from agrilogic.sim.mjcf import compile_scene\n"
            "from agrilogic.sim.render import SceneRenderer\n"
            "scene = compile_scene(hand_scene('none'), 64, 36)\n"
            "data = mujoco.MjData(scene.model)\n"
            "mujoco.mj_forward(scene.model, data)\n"
            "with SceneRenderer(scene) as r:\n"
            "    assert r.observe(data).rgb.shape == (36, 64, 3)\n"
            "import torchvision\n"
            "print('loaded', torchvision.__name__)\n")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "PYTHONPATH": os.pathsep.join([str(Path(__file__).resolve().parents[1]), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0 and "loaded torchvision" in out.stdout, (out.returncode, out.stderr[-400:])
