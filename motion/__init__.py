"""The motion layer: Section 3.4 of the paper (geometry, IK, collision, planning, the gate)."""
