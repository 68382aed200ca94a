"""RGB, metric depth and instance segmentation from the D435i-like camera, headless.

Set ``MUJOCO_GL=egl`` (or ``osmesa``) before importing mujoco to render without a
display. Intrinsics follow the pinhole model of Eq. (24): square pixels,
``fx = fy = (H/2) / tan(fovy/2)``, principal point at the image centre (OpenCV
pixel-centre convention). ``T_base_camera`` maps optical-frame points (x right,
y down, z forward) into the robot base frame, Eq. (25).
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.collision_bits import TOOL_GROUP
from agrilogic.sim.mjcf import D435I_FOVY_DEG, CompiledScene
from motion.camera import Intrinsics

HIDDEN_GROUP = 5


def d435i_intrinsics(width: int, height: int, fovy_deg: float = D435I_FOVY_DEG) -> Intrinsics:
    """The rendering camera's intrinsics at ``width`` x ``height``: the motion layer's pinhole
    model (one definition for both), square pixels, centre at the image centre."""
    f = (height / 2.0) / math.tan(math.radians(fovy_deg) / 2.0)
    return Intrinsics(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)


def project(intrinsics: Intrinsics, p_c: np.ndarray) -> np.ndarray:
    """Optical-frame points (N, 3) [m] to pixel coordinates (N, 2), the inverse of Eq. (24)."""
    z = np.maximum(p_c[:, 2], 1e-3)
    return np.column_stack([intrinsics.fx * p_c[:, 0] / z + intrinsics.cx,
                            intrinsics.fy * p_c[:, 1] / z + intrinsics.cy])


@dataclass(frozen=True)
class Observation:
    """One RGB-D frame: rgb (H, W, 3) uint8, depth_m (H, W) float32 [m, 0 = no return],
    instance (H, W) int32 part ids (0 = background), and the camera model."""

    rgb: np.ndarray
    depth_m: np.ndarray
    instance: np.ndarray
    intrinsics: Intrinsics
    T_base_camera: np.ndarray


def check_resolution(width: int, height: int) -> None:
    """Raise InputError for sizes the renderer cannot produce."""
    if not (16 <= width <= 3840 and 16 <= height <= 2160):
        raise InputError("--width/--height",
                         f"resolution {width}x{height} outside 16x16..3840x2160")


class _MjRenderer(Protocol):
    """The part of ``mujoco.Renderer`` used here (mujoco ships no type stubs)."""

    def update_scene(self, data: object, camera: str, scene_option: object) -> None: ...

    def render(self) -> np.ndarray: ...

    def enable_depth_rendering(self) -> None: ...

    def disable_depth_rendering(self) -> None: ...

    def enable_segmentation_rendering(self) -> None: ...

    def disable_segmentation_rendering(self) -> None: ...

    def close(self) -> None: ...


def load_triton_before_gl() -> None:
    """Import triton, where it is installed (torch brings it), before the first GL context exists.

    Its LLVM and the one Mesa's software renderer loads for ``MUJOCO_GL=egl`` clash: once a frame
    has been rendered, importing triton (which torchvision does, through ``torch._dynamo``) ends the
    process with a segmentation fault. Loaded first, both work. A campaign that renders and then
    perceives with the scene-graph model is such a process (triton 3.8, Mesa llvmpipe)."""
    if importlib.util.find_spec("triton") is not None:
        import triton  # noqa: F401


class SceneRenderer:
    """Owns the offscreen contexts for one compiled scene; use as a context manager."""

    def __init__(self, scene: CompiledScene, mask_scale: int = 2) -> None:
        load_triton_before_gl()
        import mujoco

        check_resolution(scene.width, scene.height)
        self._mj = mujoco
        self.scene = scene
        self.model = scene.model
        self.mask_scale = max(1, int(mask_scale))
        self._main: _MjRenderer = mujoco.Renderer(self.model, scene.height, scene.width)
        self._small: _MjRenderer | None = None
        self._views: dict[tuple[int, int], _MjRenderer] = {}
        self.cam_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "d435i")
        self.intrinsics = d435i_intrinsics(scene.width, scene.height)

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._main.close()
        for r in [self._small, *self._views.values()]:
            if r is not None:
                r.close()

    def _option(self, show_tools: bool) -> object:
        opt = self._mj.MjvOption()
        opt.geomgroup[:] = 1
        opt.geomgroup[TOOL_GROUP] = 1 if show_tools else 0
        opt.geomgroup[HIDDEN_GROUP] = 0
        return opt

    def T_base_camera(self, data: object) -> np.ndarray:
        """Optical camera frame -> base frame (4x4), Eq. (25)."""
        t = np.eye(4)
        r = np.asarray(data.cam_xmat[self.cam_id]).reshape(3, 3)  # type: ignore[attr-defined]
        t[:3, :3] = r @ np.diag([1.0, -1.0, -1.0])
        t[:3, 3] = data.cam_xpos[self.cam_id]  # type: ignore[attr-defined]
        return t

    def observe(self, data: object) -> Observation:
        """Render RGB, depth [m] and instance ids from the d435i camera (arms hidden)."""
        r, opt = self._main, self._option(show_tools=False)
        r.update_scene(data, camera="d435i", scene_option=opt)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        r.update_scene(data, camera="d435i", scene_option=opt)
        depth = r.render().astype(np.float32)
        r.disable_depth_rendering()
        depth[depth > 30.0] = 0.0
        instance = self._segment(r, data, opt)
        for a in (rgb, depth, instance):
            a.setflags(write=False)
        return Observation(rgb, depth, instance, self.intrinsics, self.T_base_camera(data))

    def _segment(self, r: _MjRenderer, data: object, opt: object) -> np.ndarray:
        r.enable_segmentation_rendering()
        r.update_scene(data, camera="d435i", scene_option=opt)
        seg = r.render()
        r.disable_segmentation_rendering()
        ids = np.where(seg[..., 1] == int(self._mj.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
        return self.scene.geom_part[ids].astype(np.int32)

    def overview(self, data: object, width: int = 480, height: int = 320) -> np.ndarray:
        """A third-person RGB view with the arm tools shown (for GIFs)."""
        key = (height, width)
        if key not in self._views:
            self._views[key] = self._mj.Renderer(self.model, height, width)
        r = self._views[key]
        r.update_scene(data, camera="overview", scene_option=self._option(show_tools=True))
        return r.render().copy()

    def full_masks(self, data: object, part_ids: list[int]) -> dict[int, np.ndarray]:
        """Each part's full (unoccluded) projected mask at 1/mask_scale resolution.

        Parts are coloured into layers whose projected boxes do not overlap; each layer
        is rendered alone, so one segmentation pass yields the full mask of all its parts.
        """
        mj, model = self._mj, self.model
        s = self.mask_scale
        h, w = self.scene.height // s, self.scene.width // s
        if self._small is None:
            self._small = mj.Renderer(model, h, w)
        boxes = {pid: self._projected_box(data, pid, w, h) for pid in part_ids}
        layers: list[list[int]] = []
        for pid in part_ids:
            for layer in layers:
                if all(not _overlap(boxes[pid], boxes[q]) for q in layer):
                    layer.append(pid)
                    break
            else:
                layers.append([pid])
        saved = model.geom_group.copy()  # type: ignore[attr-defined]
        gp = self.scene.geom_part[:-1]
        out: dict[int, np.ndarray] = {}
        try:
            for layer in layers:
                model.geom_group[:] = HIDDEN_GROUP  # type: ignore[attr-defined]
                model.geom_group[np.isin(gp, layer)] = 0  # type: ignore[attr-defined]
                inst = self._segment(self._small, data, self._option(show_tools=False))
                for pid in layer:
                    out[pid] = inst == pid
        finally:
            model.geom_group[:] = saved  # type: ignore[attr-defined]
        return out

    def _projected_box(self, data: object, pid: int, w: int, h: int) -> tuple[float, ...]:
        t = self.T_base_camera(data)
        gids = np.flatnonzero(self.scene.geom_part[:-1] == pid)
        pts: list[np.ndarray] = []
        for g in gids:
            c = np.asarray(data.geom_xpos[g])  # type: ignore[attr-defined]
            size = self.model.geom_size[g]  # type: ignore[attr-defined]
            if self.model.geom_type[g] == self._mj.mjtGeom.mjGEOM_CAPSULE:  # type: ignore[attr-defined]
                axis = np.asarray(data.geom_xmat[g]).reshape(3, 3)[:, 2]  # type: ignore[attr-defined]
                ends, rad = [c - axis * size[1], c + axis * size[1]], size[0]
            else:
                ends, rad = [c], float(np.max(size))
            for e in ends:
                pts.extend(e + rad * np.array([sx, sy, sz]) for sx in (-1, 1) for sy in (-1, 1)
                           for sz in (-1, 1))
        p_c = (np.asarray(pts) - t[:3, 3]) @ t[:3, :3]
        uv = project(d435i_intrinsics(w, h), p_c)
        return (uv[:, 0].min() - 2, uv[:, 1].min() - 2, uv[:, 0].max() + 2, uv[:, 1].max() + 2)


def _overlap(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return not (a[2] < b[0] or b[2] < a[0] or a[3] < b[1] or b[3] < a[1])
