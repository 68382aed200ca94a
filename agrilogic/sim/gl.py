"""The OpenGL back-end MuJoCo renders with (``MUJOCO_GL``), checked before MuJoCo is imported.

MuJoCo reads ``MUJOCO_GL`` when it is first imported and raises a bare ``RuntimeError`` for a value
it does not know (``MUJOCO_GL=bogus``), which would surface as an internal error. Every command
that simulates calls :func:`check_mujoco_gl` first (``sim ...``, each campaign trial), so a bad
value is one line and exit 2 instead.
"""

from __future__ import annotations

import os
import platform

from agrilogic.errors import BackendError

#: The values MuJoCo accepts on every platform (mujoco/rendering/classic/gl_context.py).
_COMMON = ("", "disable", "disabled", "off", "false", "0", "enable", "enabled", "on", "true", "1", "glfw")
_BY_SYSTEM = {"Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}


def valid_backends(system: str | None = None) -> tuple[str, ...]:
    """The ``MUJOCO_GL`` values MuJoCo accepts on ``system`` (default: this machine's)."""
    return _COMMON + _BY_SYSTEM.get(system or platform.system(), ())


class MujocoGLError(BackendError):
    """``MUJOCO_GL`` names no OpenGL back-end MuJoCo knows (exit 2)."""


def check_mujoco_gl(default: str | None = "egl") -> str:
    """Set ``MUJOCO_GL`` to ``default`` when unset, and check its value; returns it.

    Raises:
        MujocoGLError: a value MuJoCo would refuse at import.
    """
    if default is not None:
        os.environ.setdefault("MUJOCO_GL", default)
    value = os.environ.get("MUJOCO_GL", "")
    if value.lower().strip() not in valid_backends():
        shown = "".join(c if c.isprintable() else "?" for c in value[:40])
        named = ", ".join(v for v in valid_backends() if v in ("egl", "osmesa", "glfw", "glx", "wgl", "cgl"))
        raise MujocoGLError(f"MUJOCO_GL={shown!r} is no OpenGL back-end MuJoCo knows (headless rendering: "
                            f"MUJOCO_GL=egl or osmesa; accepted here: {named})")
    return value
