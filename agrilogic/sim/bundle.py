"""Scene bundles: one observed canopy as files the rest of the tools read.

A bundle directory holds ``rgb.png``, ``depth.npy`` (float32 metres, 0 = no return),
``seg.png`` (uint16 ground-truth object ids, 0 = none) and ``seg.npy`` (the same, int32),
``scene.json`` (the core scene format; its ``sim`` block says how to regenerate it),
``gt.json`` (reference labels by the rule sheet) and ``preview.png``.
"""

from __future__ import annotations

import io
import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.scene import GROUND_TRUTH_KEY
from agrilogic.sim.approach_access import approach_alone
from agrilogic.sim.canopy import (
    Canopy,
    UnplantableDraw,
    generate_canopy,
    get_scenario,
    place_canopy,
)
from agrilogic.sim.ground_truth import GroundTruthGraph, GTConfig, graph_block, graph_records, observe_scene
from agrilogic.sim.labels import RuleSheet, reference_labels
from agrilogic.sim.mjcf import CompiledScene, compile_scene
from agrilogic.sim.preview import draw_preview
from agrilogic.sim.render import Observation, SceneRenderer, check_resolution
from agrilogic.sim.robot_mjcf import RobotMJCF
from perception.image_io import load_npy_bounded, read_rgb

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

    from motion.feasibility import FeasibilityGate

BUNDLE_VERSION = 1
DEFAULT_GT, DEFAULT_SHEET = GTConfig(), RuleSheet()  # frozen, so safe as defaults
FILES = ("rgb.png", "depth.npy", "seg.png", "seg.npy", "scene.json", "gt.json", "preview.png")


def scene_id_for(seed: int) -> str:
    return f"sim-{int(seed):06d}"


def mask_scale_for(width: int) -> int:
    """Full-mask passes run at about 320 px wide (1280 -> 1/4, 640 -> 1/2)."""
    return max(1, width // 320)


@dataclass
class SimScene:
    """A live simulated scene: compiled model, MuJoCo data, renderer, latest observation.

    Not a value: ``data`` advances when the arms act. ``close()`` frees the renderer.
    """

    canopy: Canopy
    compiled: CompiledScene
    data: object
    renderer: SceneRenderer
    obs: Observation
    graph: GroundTruthGraph
    labels: dict[str, object]
    gt_config: GTConfig = field(default_factory=GTConfig)
    sheet: RuleSheet = field(default_factory=RuleSheet)

    def close(self) -> None:
        self.renderer.close()

    def reobserve(self, scene_id: str | None = None) -> tuple[Observation, GroundTruthGraph]:
        """Render again from the current state and regenerate ground truth, named ``scene_id``
        (default: the scene's own; an execution names the scene the plan was made on)."""
        import mujoco

        mujoco.mj_forward(self.compiled.model, self.data)
        return observe_scene(self.renderer, self.data, scene_id or str(self.graph["scene_id"]),
                             self.gt_config)


def scene_from_canopy(canopy: Canopy, width: int = 1280, height: int = 720,
                      gt_config: GTConfig = DEFAULT_GT,
                      sheet: RuleSheet = DEFAULT_SHEET, arms: str = "proxy",
                      robot: RobotMJCF | None = None, gate: FeasibilityGate | None = None) -> SimScene:
    """Compile, render and label any canopy (generated or hand-built).

    ``arms``: ``"proxy"`` (fingertip tools) or ``"robot"`` (``robot``'s arms, at home).
    ``gate``: a motion gate; the reference target is then the first ranked candidate whose
    reference plan it accepts (agrilogic/sim/labels.py).
    The arms are hidden from the observation, so they do not change images or labels.
    """
    import mujoco

    check_resolution(width, height)
    compiled = compile_scene(canopy, width, height, arms, robot)
    data = mujoco.MjData(compiled.model)
    if robot is not None and arms == "robot":
        robot.apply_home(compiled.model, data)
    mujoco.mj_forward(compiled.model, data)
    renderer = SceneRenderer(compiled, mask_scale_for(width))
    obs, graph = observe_scene(renderer, data, scene_id_for(canopy.seed), gt_config)
    # the label's cooperation asks whether the approach alone has access (agrilogic/sim/labels.py)
    labels = reference_labels(graph, canopy, sheet, gate,
                              approach_alone(canopy, compiled, data, graph))
    graph["sim"] = {"version": BUNDLE_VERSION, "seed": canopy.seed,
                    "scenario": canopy.scenario, "variant": canopy.variant, "width": width,
                    "height": height, "lighting": asdict(canopy.lighting),
                    # the cart stop (agrilogic/sim/placement.py): the row's shift in B [m]
                    "placement_m": list(canopy.placement_m)}
    return SimScene(canopy, compiled, data, renderer, obs, graph, labels, gt_config, sheet)


def build_scene(seed: int, scenario: str, width: int = 1280, height: int = 720,
                variant: int = 0, gt_config: GTConfig = DEFAULT_GT,
                sheet: RuleSheet = DEFAULT_SHEET, arms: str = "proxy",
                robot: RobotMJCF | None = None, gate: FeasibilityGate | None = None,
                placement_m: tuple[float, float] = (0.0, 0.0)) -> SimScene:
    """Generate, compile, render and label one canopy variant (no label search), seen
    from the cart stop ``placement_m`` (the row's shift in B [m], agrilogic/sim/placement.py)."""
    check_resolution(width, height)
    canopy = generate_canopy(seed, scenario, variant=variant)
    if any(placement_m):
        canopy = place_canopy(canopy, float(placement_m[0]), float(placement_m[1]))
    return scene_from_canopy(canopy, width, height, gt_config, sheet, arms, robot, gate)


def generate_scene(seed: int, scenario: str, width: int = 1280, height: int = 720,
                   max_variants: int = 16, gt_config: GTConfig = DEFAULT_GT,
                   sheet: RuleSheet = DEFAULT_SHEET) -> SimScene:
    """The first variant (0, 1, ...) whose reference labels match the scenario's intent.

    Deterministic per (seed, scenario). A variant whose row leaves no room for the planted
    situation (:class:`~agrilogic.sim.canopy.UnplantableDraw`) is skipped; if none of
    ``max_variants`` matches, the last planted one is returned with
    ``labels["matches_scenario"] = False``, and UnplantableDraw is raised if none could be planted.
    """
    intended = get_scenario(scenario).intended
    check_resolution(width, height)
    scene: SimScene | None = None
    for variant in range(max(1, max_variants)):
        try:
            canopy = generate_canopy(seed, scenario, variant=variant)
        except UnplantableDraw:
            continue  # this draw has no room for the planted situation: the next variant
        if scene is not None:
            scene.close()
        scene = scene_from_canopy(canopy, width, height, gt_config, sheet)
        if (scene.labels["task"], scene.labels["cooperation"]) == intended:
            break
    if scene is None:
        raise UnplantableDraw(f"none of the {max(1, max_variants)} canopy variants leaves room "
                              "for the scenario's planted situation", f"{scenario} seed {seed}")
    scene.labels["matches_scenario"] = (scene.labels["task"],
                                        scene.labels["cooperation"]) == intended
    scene.labels["intended"] = {"task": intended[0], "cooperation": intended[1]}
    return scene


def _gt_id_image(obs: Observation, graph: GroundTruthGraph) -> np.ndarray:
    lut = np.zeros(int(obs.instance.max()) + 1, dtype=np.int32)
    for o in graph_records(graph, "objects"):
        lut[int(o["sim_part"])] = int(o["id"])
    ids: np.ndarray = lut[obs.instance]
    return ids


def write_bundle(scene: SimScene, out_dir: str | os.PathLike[str]) -> Path:
    """Write the bundle files for ``scene`` into ``out_dir`` (created if missing)."""
    from PIL import Image  # optional extra (sim): only the image files need it

    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(out), f"cannot create bundle directory ({exc.strerror})") from None
    seg = _gt_id_image(scene.obs, scene.graph)
    write_atomic(out / "rgb.png", _png(Image.fromarray(scene.obs.rgb)))
    write_atomic(out / "depth.npy", _npy(scene.obs.depth_m.astype(np.float32)))
    write_atomic(out / "seg.npy", _npy(seg))
    write_atomic(out / "seg.png", _png(Image.fromarray(seg.astype(np.uint16))))
    # the file declares itself ground truth (agrilogic/schemas/scene.schema.json): planning on it
    # keeps every relation; the in-memory graph does not carry the mark, so a perturbed copy of it
    # (a campaign's noise:PRESET) is never taken for ground truth
    marked = {**scene.graph, GROUND_TRUTH_KEY: True}
    write_atomic(out / "scene.json", json.dumps(marked, indent=2, sort_keys=False) + "\n")
    write_atomic(out / "gt.json", json.dumps(scene.labels, indent=2, sort_keys=False) + "\n")
    write_atomic(out / "preview.png", _png(draw_preview(scene.obs.rgb, scene.graph, scene.labels)))
    return out


def _png(image: PILImage) -> bytes:
    """A PIL image as PNG bytes (serialised in memory, then written atomically)."""
    buf = io.BytesIO()
    image.save(buf, format="PNG")
    return buf.getvalue()


def _npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


@dataclass(frozen=True)
class Bundle:
    """A bundle read back from disk (arrays are read-only)."""

    path: Path
    scene: dict[str, object]
    gt: dict[str, object]
    rgb: np.ndarray
    depth_m: np.ndarray
    seg: np.ndarray

    @property
    def sim(self) -> dict[str, Any]:
        """A copy of the scene's ``sim`` block (how to regenerate it)."""
        return dict(graph_block(self.scene, "sim"))


def read_bundle(path: str | os.PathLike[str]) -> Bundle:
    """Read a bundle; raises InputError naming the missing, malformed or oversized file."""
    root = Path(path)
    if not root.is_dir():
        raise InputError(str(root), "not a scene bundle directory")
    for name in ("rgb.png", "depth.npy", "seg.npy", "scene.json", "gt.json"):
        if not (root / name).is_file():
            raise InputError(str(root / name), "missing from the scene bundle")
    docs = []
    for name in ("scene.json", "gt.json"):
        try:
            docs.append(json.loads((root / name).read_text()))
        except json.JSONDecodeError as exc:
            raise InputError(f"{root / name}:{exc.lineno}", f"invalid JSON ({exc.msg})") from None
    if "sim" not in docs[0]:
        raise InputError(str(root / "scene.json"), "no 'sim' block: not a simulated scene")
    # each size checked from its header before it is decoded (perception/image_io.py's bounds)
    arrays = [read_rgb(root / "rgb.png"), load_npy_bounded(root / "depth.npy"), load_npy_bounded(root / "seg.npy")]
    for a in arrays:
        a.setflags(write=False)
    return Bundle(root, docs[0], docs[1], *arrays)


def rebuild_scene(bundle: Bundle, arms: str = "proxy",
                  robot: RobotMJCF | None = None) -> SimScene:
    """Regenerate the live scene a bundle was written from (deterministic per seed),
    with ``arms`` (``proxy`` or ``robot``) to act in it."""
    sim = bundle.sim
    dx, dy = (float(v) for v in sim.get("placement_m", (0.0, 0.0)))  # older bundles: none
    return build_scene(int(sim["seed"]), str(sim["scenario"]), int(sim["width"]),
                       int(sim["height"]), int(sim["variant"]), arms=arms, robot=robot,
                       placement_m=(dx, dy))
