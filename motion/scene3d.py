"""Scene objects in 3-D: every box with its depth, back-projected into the base frame.

Eqs. (24)-(25) give each object's centre p^B. Box extents are scaled to metres at the
object's depth (w_m = w_px * d / f). Objects whose depth is missing, zero, NaN or out of
range are kept aside as :class:`ObjectProblem` records (code ``bad_depth``); boxes whose
centre lies outside the image are ``bad_camera`` records. Nothing gets a default depth.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agrilogic.errors import SceneError
from agrilogic.scene import Scene
from motion.camera import Camera, FloatArray, back_project, frozen_array
from motion.depth import load_depth_image, scene_depths
from motion.errors import DepthError

# Mirrors ontology/greenhouse.yaml `rigidity_from_class` (Eq. 17; checked by the tests).
RIGID_CLASSES: frozenset[str] = frozenset({"stem", "pedicel", "fruit"})
FLEXIBLE_CLASSES: frozenset[str] = frozenset({"leaf"})
MIN_DEPTH_M = 0.05  # closer than a D435i can measure
MAX_DEPTH_M = 10.0  # farther than a D435i can measure
# A stem whose box the image's top or bottom edge cuts goes on beyond it: its capsule is carried
# this far [m] past that edge, so a forearm passing above or below the image meets it too.
STEM_BEYOND_IMAGE_M = 0.5
EDGE_PX = 1.0  # a box within this many pixels of the image's border is cut by it


@dataclass(frozen=True)
class ObjectGeometry:
    """One scene object in 3-D.

    Attributes:
        object_id, cls: the scene id and class.
        rigid: Eq. (17) rigidity of the class (leaves are flexible, everything else rigid).
        bbox_px: (x1, y1, x2, y2) [px].
        depth_m: depth along the optical axis at the box centre [m].
        depth_source: ``center_3d``, ``depth`` or ``depth_image``.
        p_camera, p_base: the centre in the camera and base frames [m].
        half_width_m, half_height_m: half the box size at the object's depth [m].
        segment_base: (2, 3) end points [m] of the box's long mid-line, shortened by the
            half short side: the axis of the capsule that models a stem or pedicel.
    """

    object_id: int
    cls: str
    rigid: bool
    bbox_px: tuple[float, float, float, float]
    depth_m: float
    depth_source: str
    p_camera: FloatArray
    p_base: FloatArray
    half_width_m: float
    half_height_m: float
    segment_base: FloatArray

    @property
    def radius_m(self) -> float:
        """Radius of the sphere (fruit) or capsule (stem) modelling the object [m]."""
        if self.cls == "fruit":
            return 0.5 * (self.half_width_m + self.half_height_m)
        return min(self.half_width_m, self.half_height_m)


@dataclass(frozen=True)
class ObjectProblem:
    """An object that could not be placed in 3-D; ``code`` is ``bad_depth`` or ``bad_camera``."""

    object_id: int
    cls: str
    code: str
    reason: str


@dataclass(frozen=True)
class SceneGeometry:
    """The 3-D scene: the camera used, the placed objects and the ones that could not be."""

    camera: Camera
    objects: tuple[ObjectGeometry, ...]
    problems: tuple[ObjectProblem, ...]

    def get(self, object_id: int) -> ObjectGeometry | None:
        """The placed object with this id, or None."""
        return next((o for o in self.objects if o.object_id == object_id), None)

    def problem(self, object_id: int) -> ObjectProblem | None:
        """Why the object with this id could not be placed, or None."""
        return next((p for p in self.problems if p.object_id == object_id), None)

    def classes(self) -> dict[int, str]:
        """Class of every object in the scene, placed or not."""
        out = {o.object_id: o.cls for o in self.objects}
        out.update({p.object_id: p.cls for p in self.problems})
        return out


def reconstruct(
    scene: Mapping[str, object], camera: Camera, scene_dir: Path | None = None
) -> SceneGeometry:
    """Place every object of ``scene`` in the base frame (Eqs. 24-25).

    Depth comes from the object's ``center_3d`` (camera frame), else its ``depth``,
    else the scene's ``depth_image`` (motion/depth.py:scene_depths: the box median, the front
    surface of a leaf or pedicel, or for a fruit that a leaf fills the box of, what lies behind it).

    Raises:
        SceneError: an object lacks an integer id, a class or a 4-number box.
        DepthError: a depth value is not a number, or the depth image cannot be read.
    """
    objects = scene.get("objects", [])
    if not isinstance(objects, list):
        raise SceneError("scene.objects", "must be a list")
    image = _depth_image(scene, camera, scene_dir)
    checked = [_box(obj, index) for index, obj in enumerate(objects)]
    depths = _image_depths(image, [c[1] for c in checked], [c[2] for c in checked])
    return _geometry(camera, [_place(*c, obj, index, camera, z)
                              for index, (c, obj, z) in enumerate(zip(checked, objects, depths, strict=True))])


def reconstruct_scene(scene: Scene, camera: Camera, scene_dir: Path | None = None) -> SceneGeometry:
    """:func:`reconstruct` for an admitted :class:`~agrilogic.scene.Scene`: its ids, classes and
    boxes were checked when it was built, so only the depth keys (``center_3d``, ``depth``,
    the scene's ``depth_image``) are read from the extras.

    Raises:
        DepthError: a depth value is not a number, or the depth image cannot be read.
    """
    image = _depth_image(scene.extras, camera, scene_dir)
    depths = _image_depths(image, [o.cls for o in scene.objects], [o.bbox_px for o in scene.objects])
    return _geometry(camera, [_place(o.id, o.cls, o.bbox_px, o.extras, index, camera, z)
                              for index, (o, z) in enumerate(zip(scene.objects, depths, strict=True))])


def _image_depths(image: FloatArray | None, classes: list[str], boxes: list[tuple[float, float, float, float]]
                  ) -> list[float | None]:
    """Each object's depth from the depth image (motion/depth.py:scene_depths), or None without one."""
    if image is None:
        return [None] * len(boxes)
    return list(scene_depths(image, boxes, classes))


def _geometry(camera: Camera, results: list[ObjectGeometry | ObjectProblem]) -> SceneGeometry:
    placed = tuple(r for r in results if isinstance(r, ObjectGeometry))
    problems = tuple(r for r in results if isinstance(r, ObjectProblem))
    return SceneGeometry(camera, placed, problems)


def _depth_image(scene: Mapping[str, object], camera: Camera, scene_dir: Path | None) -> FloatArray | None:
    """The scene's ``depth_image`` (a path relative to ``scene_dir``), checked against the camera size."""
    if scene.get("depth_image") is None:
        return None
    path = Path(str(scene["depth_image"]))
    image = load_depth_image(path if path.is_absolute() else (scene_dir or Path()) / path)
    size = (camera.intrinsics.height, camera.intrinsics.width)
    if image.shape != size:
        raise DepthError(f"depth image is {image.shape[1]}x{image.shape[0]}, camera is "
                         f"{size[1]}x{size[0]}", "scene.depth_image")
    return image


def _box(obj: object, index: int) -> tuple[int, str, tuple[float, float, float, float]]:
    """The id, class and box of a raw scene object (the JSON edge: checked here)."""
    where = f"scene.objects[{index}]"
    if not isinstance(obj, Mapping):
        raise SceneError(where, "must be an object")
    oid, cls, bbox = obj.get("id"), obj.get("class"), obj.get("bbox")
    if isinstance(oid, bool) or not isinstance(oid, int):
        raise SceneError(where, f"id must be an integer, got {oid!r}")
    if not isinstance(cls, str):
        raise SceneError(where, f"class must be a string, got {cls!r}")
    if (not isinstance(bbox, list | tuple) or len(bbox) != 4
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in bbox)):
        raise SceneError(where, f"bbox must be [x1, y1, x2, y2] in pixels, got {bbox!r}")
    x1, y1, x2, y2 = (float(v) for v in bbox)
    if not (x2 > x1 and y2 > y1):
        raise SceneError(where, f"bbox must have x2 > x1 and y2 > y1, got {list(bbox)}")
    return oid, cls, (x1, y1, x2, y2)


def beyond_image(segment: FloatArray, top: bool, bottom: bool) -> FloatArray:
    """A stem's capsule axis (end 0 at its box's top, end 1 at its bottom) carried
    :data:`STEM_BEYOND_IMAGE_M` past each image edge that cuts its box, along the axis."""
    a, b = np.asarray(segment[0], dtype=np.float64), np.asarray(segment[1], dtype=np.float64)
    n = float(np.linalg.norm(a - b))
    if n == 0.0 or not (top or bottom):
        return segment
    d = (a - b) / n  # from the bottom end towards the top end
    return np.array([a + d * STEM_BEYOND_IMAGE_M if top else a,
                     b - d * STEM_BEYOND_IMAGE_M if bottom else b])


def _place(
    oid: int, cls: str, bbox: tuple[float, float, float, float], obj: Mapping[str, object], index: int,
    camera: Camera, image_depth: float | None,
) -> ObjectGeometry | ObjectProblem:
    """Place one checked box at its depth (``obj``: where its depth keys are read; ``image_depth``:
    its depth from the scene's depth image, None without one)."""
    where = f"scene.objects[{index}]"
    x1, y1, x2, y2 = bbox
    u, v = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    intr = camera.intrinsics
    if not intr.contains(u, v):
        return ObjectProblem(oid, cls, "bad_camera", f"its box centre ({u:.0f}, {v:.0f}) px lies "
                             f"outside the {intr.width}x{intr.height} camera image")
    if obj.get("center_3d") is not None:
        c3 = obj["center_3d"]
        if (not isinstance(c3, list | tuple) or len(c3) != 3
                or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in c3)):
            raise DepthError(f"center_3d must be [x, y, z] in metres, got {c3!r}", where)
        p_camera, depth, source = frozen_array(c3), float(c3[2]), "center_3d"
    else:
        if obj.get("depth") is not None:
            raw = obj["depth"]
            if isinstance(raw, bool) or not isinstance(raw, int | float):
                raise DepthError(f"depth must be a number in metres, got {raw!r}", where)
            depth, source = float(raw), "depth"
        elif image_depth is not None:
            depth, source = image_depth, "depth_image"
        else:
            return ObjectProblem(oid, cls, "bad_depth", "it has no depth (no depth, center_3d "
                                 "or depth image)")
        p_camera = None
    if not math.isfinite(depth) or not MIN_DEPTH_M <= depth <= MAX_DEPTH_M:
        what = "no valid depth pixels inside its box" if source == "depth_image" else (
            f"its {source} gives depth {depth!r} m")
        return ObjectProblem(oid, cls, "bad_depth", f"{what} (valid range "
                             f"{MIN_DEPTH_M}-{MAX_DEPTH_M} m)")
    if p_camera is None:
        p_camera = back_project(u, v, depth, intr)
    hw, hh = 0.5 * (x2 - x1) * depth / intr.fx, 0.5 * (y2 - y1) * depth / intr.fy
    # The long mid-line of the box at the object's depth, shortened by the half short side.
    if (y2 - y1) >= (x2 - x1):
        inset = min(hw / depth * intr.fy, 0.5 * (y2 - y1))
        ends = [(u, y1 + inset), (u, y2 - inset)]
    else:
        inset = min(hh / depth * intr.fx, 0.5 * (x2 - x1))
        ends = [(x1 + inset, v), (x2 - inset, v)]
    offset = np.asarray(p_camera) - back_project(u, v, depth, intr)
    segment = np.array([camera.to_base(back_project(a, b, depth, intr) + offset) for a, b in ends])
    if cls == "stem" and (y2 - y1) >= (x2 - x1):
        segment = beyond_image(segment, y1 <= EDGE_PX, y2 >= intr.height - EDGE_PX)
    return ObjectGeometry(
        object_id=oid, cls=cls, rigid=cls not in FLEXIBLE_CLASSES, bbox_px=(x1, y1, x2, y2),
        depth_m=depth, depth_source=source, p_camera=frozen_array(p_camera),
        p_base=camera.to_base(np.asarray(p_camera)), half_width_m=hw, half_height_m=hh,
        segment_base=frozen_array(segment),
    )
