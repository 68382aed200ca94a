"""In-memory URDF patches so Pinocchio 4.1 / urdfdom accept the RB-Y1 description.

Two known problems of the RB-Y1 URDF (RainbowRobotics/rby1-sdk ``models/rby1a``):

1. urdfdom rejects ``<capsule>`` collision geometry. Each capsule is recorded as a
   :class:`ShapeSpec` (radius, length of the cylindrical part, origin) and rewritten to a
   ``<cylinder>`` of the same radius and length so the file parses; the collision model
   is then built from the recorded capsules (``coal.Capsule``), not from the cylinders.
2. The wheel joints' ``<limit>`` lacks the ``effort`` attribute: ``effort="0"`` is added.

The file on disk is never modified or copied.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

_SUPPORTED = ("capsule", "cylinder", "sphere", "box")


@dataclass(frozen=True)
class ShapeSpec:
    """One collision shape of a link.

    Attributes:
        link: the URDF link it is attached to.
        kind: ``capsule``, ``cylinder``, ``sphere`` or ``box``.
        dims_m: capsule/cylinder (radius, length), sphere (radius,), box (x, y, z) [m];
            a capsule's length is that of its cylindrical part (between the cap centres).
        xyz_m, rpy_rad: the shape's origin in the link frame; the axis is the origin's z.
    """

    link: str
    kind: str
    dims_m: tuple[float, ...]
    xyz_m: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]


@dataclass(frozen=True)
class PatchedUrdf:
    """A URDF text urdfdom accepts, its collision shapes, and a log of what was patched."""

    xml: str
    shapes: tuple[ShapeSpec, ...]
    patches: tuple[str, ...]


def _triple(text: str | None) -> tuple[float, float, float]:
    values = [float(v) for v in (text or "0 0 0").split()]
    if len(values) != 3:
        raise ValueError(f"expected three numbers, got {text!r}")
    return (values[0], values[1], values[2])


def patch_urdf(text: str) -> PatchedUrdf:
    """Apply the load-time patches to URDF ``text`` and collect its collision shapes.

    Raises:
        ValueError: the text is not XML with a ``<robot>`` root.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"not valid XML ({exc})") from None
    if root.tag != "robot":
        raise ValueError(f"the root element is <{root.tag}>, not <robot>")
    shapes: list[ShapeSpec] = []
    patches: list[str] = []
    for link in root.iter("link"):
        for collision in link.findall("collision"):
            geometry = collision.find("geometry")
            shape = None if geometry is None else next(iter(geometry), None)
            if shape is None or shape.tag not in _SUPPORTED:
                kind = "nothing" if shape is None else shape.tag
                patches.append(f"{link.get('name')}: ignored <{kind}> collision geometry")
                continue
            origin = collision.find("origin")
            xyz = _triple(origin.get("xyz") if origin is not None else None)
            rpy = _triple(origin.get("rpy") if origin is not None else None)
            if shape.tag in ("capsule", "cylinder"):
                dims: tuple[float, ...] = (float(shape.get("radius", 0)),
                                           float(shape.get("length", 0)))
            elif shape.tag == "sphere":
                dims = (float(shape.get("radius", 0)),)
            else:
                dims = _triple(shape.get("size"))
            shapes.append(ShapeSpec(str(link.get("name")), shape.tag, dims, xyz, rpy))
            if shape.tag == "capsule":
                shape.tag = "cylinder"
                for key in [k for k in shape.attrib if k not in ("radius", "length")]:
                    del shape.attrib[key]
                patches.append(f"{link.get('name')}: <capsule> parsed as <cylinder>")
    for joint in root.iter("joint"):
        limit = joint.find("limit")
        if limit is not None and "effort" not in limit.attrib:
            limit.set("effort", "0")
            patches.append(f"{joint.get('name')}: <limit> given effort=\"0\"")
    return PatchedUrdf(ET.tostring(root, encoding="unicode"), tuple(shapes), tuple(patches))
