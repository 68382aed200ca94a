"""``--tool-tilts``: the tool-axis tilts the motion gate screens after the camera-facing pose.

Parsed here without importing the motion layer (``agrilogic --help`` stays light). The
default is the gate's own (``motion.tilt.TOOL_TILTS_DEG``, 15 and 30 degrees); ``none``
screens only the camera-facing orientation R_EE^B of Eq. (26), as the paper does.
"""

from __future__ import annotations

import argparse
import math

# ``--aim`` (agrilogic/sim/aim.py) re-screens the approach over these tilts: its help, shared by
# ``campaign`` and ``sim run``, and its choices (agrilogic.sim.aim.AIMS, not imported here).
AIM_CHOICES = ("none", "access")
AIM_HELP = ("closed loop, after an approach whose gripper met a leaf on the access rays: access (the default "
            "under --loop closed) backs the arm out and approaches again with the tool orientation, and the free "
            "arm, whose access rays meet the fewest leaves (camera-facing and the --tool-tilts; up to 3 "
            "approaches); none ends with the first approach (agrilogic/sim/aim.py)")

#: The largest tilt [deg] the option accepts: beyond it the tool no longer faces the canopy.
TILT_MAX_DEG = 60.0

HELP = ("tool-axis tilts [deg] the motion gate screens, each towards four sides, when an "
        "approach or push is infeasible with the camera-facing orientation of Eq. (26) "
        "(default 15,30; 'none': the camera-facing orientation only, as the paper)")


def tool_tilts(text: str) -> tuple[float, ...]:
    """``15,30`` -> (15.0, 30.0); ``none`` -> (). Raises argparse.ArgumentTypeError."""
    if text.strip().lower() == "none":
        return ()
    out = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected degrees like 15,30 or 'none', got {text!r}") from None
        if not math.isfinite(value) or not 0.0 < value <= TILT_MAX_DEG:
            raise argparse.ArgumentTypeError(
                f"each tilt must be in (0, {TILT_MAX_DEG:g}] degrees, got {part.strip()!r}")
        out.append(value)
    return tuple(dict.fromkeys(out))
