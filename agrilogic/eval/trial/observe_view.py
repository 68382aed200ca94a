"""One way to render and perceive a new view of a trial's live scene.

Shared by the look after a push (:mod:`agrilogic.eval.trial.look`, the closed loop under a
perception model) and the second view of a decision that rests on an uncertain FACT
(:mod:`agrilogic.eval.trial.second_view`); the two views are fused by
:mod:`perception.views.fuse`.

* :func:`render_view`: an RGB-D frame and the simulator's ground truth of the scene as it is now,
  from the trial camera, or from that camera moved by ``offset_m`` along its own optical axes
  (x right, y down, z forward: a small torso or cart shift). The robot's base frame B does not
  move, so every view's ``T_base_camera`` (Eq. 25) is in the same B; the camera is put back after.
* :func:`perceive_frame`: the trial's perception of one frame: none under ``gt`` (the simulator's
  graph), the error model on the frame's ground truth under ``noise``, the scene-graph model on
  the frame's image (and its depth, for the ``geometric`` and ``fused`` relation sources) under
  ``sgg``; objects placed from the frame's depth image (:func:`agrilogic.sim.perceived.ground_perceived`).
* :func:`perceive_view` and :func:`look`: the same, timed, as a :class:`View`.
"""

from __future__ import annotations

import io
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.trial.resources import pixel_model, sgg_predictor
from agrilogic.eval.trial.spec import TrialConfig, parse_perception
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.ground_truth import GroundTruthGraph
from agrilogic.sim.perceived import PerceivedScene, ground_perceived
from agrilogic.sim.render import Observation
from perception.noise import perturb_scene, preset, scale_relations
from perception.relations.depth import DepthView

SOURCES = {"gt": "ground_truth", "noise": "error_model", "sgg": "model"}


@dataclass(frozen=True)
class View:
    """One view of the live scene and what the trial's perception made of it.

    Attributes:
        perceived: the perceived scene (grounded in the simulation), or None under ``gt``.
        ground_truth: the simulator's scene graph of this view (its measurement, not the robot's).
        rgb: the frame's colour image (H, W, 3) uint8, read-only.
        depth_m: its depth image [m] (H, W), read-only.
        perception: the trial's perception spec (``gt``, ``noise:...``, ``sgg[:...]``).
        offset_m: the camera's offset from the trial camera, in its optical frame [m].
        image: where the frame's image was written (relative to the run directory), or None.
        render_s: wall time of the render and its ground truth [s].
        perceive_s: wall time of the perception [s].
    """

    perceived: PerceivedScene | None
    ground_truth: GroundTruthGraph
    rgb: np.ndarray
    depth_m: np.ndarray
    perception: str
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    image: str | None = None
    render_s: float = 0.0
    perceive_s: float = 0.0

    @property
    def graph(self) -> PerceivedScene | GroundTruthGraph:
        """What the robot acts on: the perceived scene, or the ground truth under ``gt``."""
        return self.perceived if self.perceived is not None else self.ground_truth

    @property
    def source(self) -> str:
        """``ground_truth``, ``error_model`` or ``model``: where :attr:`graph` came from."""
        return SOURCES[parse_perception(self.perception)[0]]

    def to_json(self) -> dict[str, object]:
        """Where the view came from and what it cost (not the graphs)."""
        return {"perception": self.perception, "source": self.source,
                "offset_m": [round(float(x), 4) for x in self.offset_m], "image": self.image,
                "objects": len(self.graph["objects"]), "render_s": round(self.render_s, 4),
                "perceive_s": round(self.perceive_s, 4)}


def render_view(sim: SimScene, offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
                ) -> tuple[Observation, GroundTruthGraph]:
    """The frame (:class:`agrilogic.sim.render.Observation`) and ground truth of ``sim`` now, from the
    trial camera moved by ``offset_m`` [m] along its optical axes; the camera is put back after."""
    import mujoco  # the sim extra: only a trial that renders gets here

    model: mujoco.MjModel = sim.compiled.model
    data: mujoco.MjData = sim.data
    cam = int(sim.renderer.cam_id)
    saved = np.array(model.cam_pos[cam], dtype=np.float64)
    offset = np.asarray(offset_m, dtype=np.float64)
    try:
        if offset.any():  # the camera sits in the world body: its position is in B
            r_optical = np.asarray(data.cam_xmat[cam]).reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
            model.cam_pos[cam] = saved + r_optical @ offset
        obs, graph = sim.reobserve()
    finally:
        if offset.any():
            model.cam_pos[cam] = saved
            mujoco.mj_forward(model, data)
    return obs, graph


def write_png(path: Path, rgb: np.ndarray) -> None:
    """``rgb`` as a PNG at ``path`` (written atomically; the folder is created)."""
    from PIL import Image  # Pillow is optional (the sim extra): imported where a trial renders

    png = io.BytesIO()
    Image.fromarray(np.asarray(rgb)).save(png, format="PNG")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, png.getvalue())


def perceive_frame(cfg: TrialConfig, seed: int, gt: GroundTruthGraph, depth_m: np.ndarray,
                   image_path: Path | None) -> PerceivedScene | None:
    """The trial's perception of one frame (module docstring): None under ``gt``.

    Raises:
        InputError: ``sgg`` without the frame's image on disk.
    """
    kind, arg, scale = parse_perception(cfg.perception)
    if kind == "gt":
        return None
    if kind == "noise":
        model = preset(str(arg))
        if scale != 1.0:
            model = scale_relations(model, scale)
        raw = perturb_scene(gt, model, seed).to_json()
    else:
        if image_path is None:
            raise InputError("--perception", "sgg perception needs the trial image on disk")
        predictor = sgg_predictor(str(arg), cfg.gates)
        if cfg.relations == "learned":
            raw = predictor.scene(image_path, scene_id=str(gt["scene_id"]))
        else:  # relations from the boxes and the rendered depth image, as a robot's RGB-D camera gives
            from perception.relations.scene import predict_scene  # imports torch (the perception extra)

            view = DepthView.from_camera(depth_m, gt["camera"])
            pixels = pixel_model(cfg.pixel_objects) if cfg.pixel_objects is not None else None
            raw = predict_scene(predictor, image_path, str(gt["scene_id"]), cfg.relations, view, pixels)
        raw.pop("depth_image", None)
    return ground_perceived(raw, gt, depth_m, by_id=kind == "noise")


def perceive_view(cfg: TrialConfig, seed: int, obs: Observation, gt: GroundTruthGraph, image_path: Path | None = None,
                  image_rel: str | None = None, offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
                  render_s: float = 0.0) -> View:
    """A rendered frame (``obs``, its ground truth ``gt``) perceived as the trial perceives.

    Under ``sgg`` the frame's own image is what the model sees: it is written to ``image_path``
    (a temporary file when None) first. ``image_rel``: how the record names that file.
    """
    t0 = time.perf_counter()
    if parse_perception(cfg.perception)[0] == "sgg":
        with tempfile.TemporaryDirectory() as tmp:
            path = image_path or Path(tmp) / "view.png"
            write_png(path, obs.rgb)
            perceived = perceive_frame(cfg, seed, gt, obs.depth_m, path)
    else:
        perceived, image_rel = perceive_frame(cfg, seed, gt, obs.depth_m, None), None
    return View(perceived, gt, obs.rgb, obs.depth_m, cfg.perception, tuple(float(x) for x in offset_m),  # type: ignore[arg-type]
                image_rel if image_path is not None else None, render_s, time.perf_counter() - t0)


def look(sim: SimScene, cfg: TrialConfig, seed: int, image_path: Path | None = None, image_rel: str | None = None,
         offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> View:
    """Render ``sim`` now (:func:`render_view`) and perceive the frame (:func:`perceive_view`)."""
    t0 = time.perf_counter()
    obs, gt = render_view(sim, offset_m)
    return perceive_view(cfg, seed, obs, gt, image_path, image_rel, offset_m, time.perf_counter() - t0)


__all__ = ["View", "look", "perceive_frame", "perceive_view", "render_view", "write_png"]
