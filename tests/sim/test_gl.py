"""MUJOCO_GL is checked before MuJoCo is imported: a value it would refuse is one line, exit 2."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from agrilogic.cli.exit_codes import run_command
from agrilogic.sim.gl import MujocoGLError, check_mujoco_gl, valid_backends


def test_known_back_ends_pass_and_unset_means_egl(monkeypatch: pytest.MonkeyPatch) -> None:
    for value in ("egl", "osmesa", "EGL", "glfw", ""):
        monkeypatch.setenv("MUJOCO_GL", value)
        assert check_mujoco_gl() == value
    monkeypatch.delenv("MUJOCO_GL")
    assert check_mujoco_gl() == "egl"
    assert "wgl" in valid_backends("Windows") and "egl" not in valid_backends("Windows")


@pytest.mark.parametrize("value", ["bogus", "egl2", "\x1b[31m", "x" * 300])
def test_a_bogus_back_end_is_one_line_exit_2(monkeypatch: pytest.MonkeyPatch, value: str) -> None:
    monkeypatch.setenv("MUJOCO_GL", value)
    with pytest.raises(MujocoGLError, match="no OpenGL back-end") as exc:
        check_mujoco_gl()
    line = exc.value.one_line()
    assert "\x1b" not in line and len(line) < 300
    assert run_command(lambda: len(check_mujoco_gl())) == 2


def test_sim_scene_with_a_bogus_back_end_is_exit_2_not_an_internal_error(tmp_path: Path) -> None:
    run = subprocess.run([sys.executable, "-m", "agrilogic", "sim", "scene", "--seed", "1", "--scenario", "ripe_free",
                          "--width", "32", "--height", "32", "--out", str(tmp_path / "b")],
                         capture_output=True, text=True, timeout=300, check=False,
                         env={"PATH": "/usr/bin:/bin", "MUJOCO_GL": "bogus", "HOME": str(tmp_path)})
    assert run.returncode == 2, run.stderr
    assert run.stderr.count("\n") == 1 and "MUJOCO_GL='bogus'" in run.stderr
    assert not (tmp_path / "b").exists()
