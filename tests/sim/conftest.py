"""Headless GL for the simulated-greenhouse tests; skipped without the sim extra."""

from __future__ import annotations

import importlib.util
import os

os.environ.setdefault("MUJOCO_GL", "egl")

if importlib.util.find_spec("mujoco") is None:  # the sim extra is not installed
    collect_ignore_glob = ["test_*.py"]
