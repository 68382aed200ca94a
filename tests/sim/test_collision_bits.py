"""The contact bits of the greenhouse MJCF are distinct single bits."""

from __future__ import annotations

from agrilogic.sim.collision_bits import LEAF_BITS, LEFT_ARM_BITS, RIGID_BITS, TOOL_BITS, TOOL_GROUP


def test_bits_are_distinct_powers_of_two() -> None:
    bits = [RIGID_BITS, TOOL_BITS, LEAF_BITS, LEFT_ARM_BITS]
    assert all(b & (b - 1) == 0 for b in bits) and len(set(bits)) == 4
    assert RIGID_BITS | TOOL_BITS | LEAF_BITS | LEFT_ARM_BITS == 15
    assert TOOL_GROUP == 3  # hidden from observation renders (agrilogic/sim/render.py)

