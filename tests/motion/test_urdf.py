"""In-memory URDF patches (capsule → cylinder, missing effort)."""

from __future__ import annotations

from pathlib import Path

import pytest

from motion.urdf import patch_urdf

RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"

TINY = """<robot name="tiny">
  <link name="a"><collision><origin xyz="0 0 0.1" rpy="0 1.5708 0"/>
    <geometry><capsule radius="0.05" length="0.2" coltype="3"/></geometry></collision></link>
  <link name="b"><collision><geometry><sphere radius="0.02"/></geometry></collision>
    <collision><geometry><mesh filename="x.stl"/></geometry></collision></link>
  <joint name="w" type="continuous"><parent link="a"/><child link="b"/>
    <limit velocity="1.0"/></joint>
</robot>"""


def test_capsules_become_cylinders_and_are_recorded() -> None:
    patched = patch_urdf(TINY)
    assert "<capsule" not in patched.xml and 'coltype' not in patched.xml
    assert '<cylinder radius="0.05" length="0.2"' in patched.xml
    cap, sphere = patched.shapes
    assert (cap.link, cap.kind, cap.dims_m) == ("a", "capsule", (0.05, 0.2))
    assert cap.xyz_m == (0.0, 0.0, 0.1) and cap.rpy_rad == (0.0, 1.5708, 0.0)
    assert (sphere.kind, sphere.dims_m) == ("sphere", (0.02,))
    assert 'effort="0"' in patched.xml
    assert any("ignored <mesh>" in p for p in patched.patches)


def test_not_a_robot_is_rejected() -> None:
    with pytest.raises(ValueError, match="not valid XML"):
        patch_urdf("<robot")
    with pytest.raises(ValueError, match="not <robot>"):
        patch_urdf("<sdf/>")


@pytest.mark.skipif(not RBY1.is_file(), reason="../shared RB-Y1 URDF absent")
def test_rby1_patches_parse_with_pinocchio() -> None:
    pin = pytest.importorskip("pinocchio")
    patched = patch_urdf(RBY1.read_text())
    assert len(patched.shapes) == 17 and all(s.kind == "capsule" for s in patched.shapes)
    assert sum("effort" in p for p in patched.patches) == 2  # the two wheels
    model = pin.buildModelFromXML(patched.xml)
    assert model.existJointName("right_arm_6") and model.existFrame("ee_left")
