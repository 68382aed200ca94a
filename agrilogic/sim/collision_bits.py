"""Contact bits and geom groups of the greenhouse MJCF, shared by the scene and the robot.

Rigid organs are contype 1, leaves contype 4; proxy tools and the robot's right arm contype 2,
the robot's left arm contype 8; each arm's conaffinity is rigid | leaf | the other arm. Organs
never collide with one another, so the canopy rests exactly as generated. Tools and robot geoms
sit in geom group 3, which observation renders hide (the arms are not part of the scene graph).
"""

from __future__ import annotations

RIGID_BITS, TOOL_BITS, LEAF_BITS = 1, 2, 4
LEFT_ARM_BITS = 8  # the robot's left arm (its right arm uses TOOL_BITS)
TOOL_GROUP = 3  # geom group of the arms and tools: hidden from observation renders
