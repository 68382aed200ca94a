"""The embedded parametric model: it parses, and its kinematics match the RB-Y1 figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.embedded import arm_joints, embedded_urdf
from motion.urdf import patch_urdf

pin = pytest.importorskip("pinocchio")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"


def test_embedded_urdf_parses_with_the_same_patches() -> None:
    patched = patch_urdf(embedded_urdf())
    model = pin.buildModelFromXML(patched.xml)
    names = {model.names[i] for i in range(model.njoints)}
    assert {f"{s}_arm_{i}" for s in ("left", "right") for i in range(7)} <= names
    assert {f"torso_{i}" for i in range(6)} <= names and {"head_0", "head_1"} <= names
    assert all(s.kind == "capsule" for s in patched.shapes) and len(patched.shapes) == 11


def test_arms_are_mirror_images() -> None:
    right, left = arm_joints("right"), arm_joints("left")
    assert right[0].xyz_m[1] == -left[0].xyz_m[1]
    assert (right[1].lower_rad, right[1].upper_rad) == (-left[1].upper_rad, -left[1].lower_rad)


@pytest.mark.skipif(not RBY1.is_file(), reason="../shared RB-Y1 URDF absent")
def test_forward_kinematics_and_limits_match_the_rby1() -> None:
    emb = pin.buildModelFromXML(patch_urdf(embedded_urdf()).xml)
    real = pin.buildModelFromXML(patch_urdf(RBY1.read_text()).xml)
    joints = [f"torso_{i}" for i in range(6)] + ["head_0", "head_1"] + [
        f"{s}_arm_{i}" for s in ("right", "left") for i in range(7)]
    for name in joints:
        je, jr = emb.getJointId(name), real.getJointId(name)
        ie, ir = emb.joints[je].idx_q, real.joints[jr].idx_q
        assert emb.lowerPositionLimit[ie] == pytest.approx(real.lowerPositionLimit[ir], abs=1e-3)
        assert emb.upperPositionLimit[ie] == pytest.approx(real.upperPositionLimit[ir], abs=1e-3)
    rng = np.random.default_rng(0)
    de, dr = emb.createData(), real.createData()
    for _ in range(5):
        qe, qr = pin.neutral(emb), pin.neutral(real)
        for name in joints:
            v = rng.uniform(-1.0, 1.0)
            qe[emb.joints[emb.getJointId(name)].idx_q] = v
            qr[real.joints[real.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(emb, de, qe)
        pin.framesForwardKinematics(real, dr, qr)
        for frame in ("ee_right", "ee_left", "link_head_2"):
            me, mr = de.oMf[emb.getFrameId(frame)], dr.oMf[real.getFrameId(frame)]
            assert np.allclose(me.translation, mr.translation, atol=1e-3)
            assert np.allclose(me.rotation, mr.rotation, atol=1e-3)
