"""Scene objects in 3-D: depth sources, bad depth, bad camera, rigidity."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agrilogic.errors import SceneError
from agrilogic.scene import scene_from_json
from motion.camera import D435I_1280X720, Camera
from motion.errors import DepthError
from motion.scene3d import (
    FLEXIBLE_CLASSES,
    RIGID_CLASSES,
    STEM_BEYOND_IMAGE_M,
    reconstruct,
    reconstruct_scene,
)

T = np.eye(4)
CAM = Camera(D435I_1280X720, T)
ROOT = Path(__file__).resolve().parents[2]


def scene(*objects: dict, **extra: object) -> dict:
    return {"objects": list(objects), **extra}


def test_depth_and_center_3d_agree() -> None:
    a = {"id": 1, "class": "fruit", "bbox": [600, 320, 680, 400], "depth": 0.5}
    b = {"id": 2, "class": "fruit", "bbox": [600, 320, 680, 400], "center_3d": [0.0, 0.0, 0.5]}
    geo = reconstruct(scene(a, b), CAM)
    pa, pb = geo.get(1), geo.get(2)
    assert pa is not None and pb is not None
    assert np.allclose(pa.p_base, pb.p_base) and pa.depth_source == "depth"
    assert pb.depth_source == "center_3d"
    # An 80 px box at 0.5 m with f = 915 px is 43.7 mm wide.
    assert pa.half_width_m == pytest.approx(40 * 0.5 / 915.0)
    assert pa.radius_m == pytest.approx(40 * 0.5 / 915.0)


def test_depth_image_median_in_the_box(tmp_path: Path) -> None:
    depth = np.full((720, 1280), 2.0)
    depth[300:400, 600:700] = 0.6
    depth[300:310, 600:700] = 0.0  # invalid pixels are ignored
    np.save(tmp_path / "depth.npy", depth)
    obj = {"id": 1, "class": "fruit", "bbox": [600, 300, 700, 400]}
    geo = reconstruct(scene(obj, depth_image="depth.npy"), CAM, tmp_path)
    placed = geo.get(1)
    assert placed is not None and placed.depth_m == pytest.approx(0.6)
    assert placed.depth_source == "depth_image"


def test_depth_image_size_must_match_the_camera(tmp_path: Path) -> None:
    np.save(tmp_path / "depth.npy", np.ones((10, 10)))
    with pytest.raises(DepthError, match="camera is 1280x720"):
        reconstruct(scene(depth_image="depth.npy"), CAM, tmp_path)


@pytest.mark.parametrize("depth", [None, 0.0, float("nan"), -0.3, 25.0])
def test_bad_depth_is_recorded_never_defaulted(depth: float | None) -> None:
    obj = {"id": 7, "class": "stem", "bbox": [100, 100, 120, 300], "depth": depth}
    geo = reconstruct(scene(obj), CAM)
    assert geo.get(7) is None
    problem = geo.problem(7)
    assert problem is not None and problem.code == "bad_depth" and problem.cls == "stem"


def test_box_centre_outside_the_image_is_bad_camera() -> None:
    obj = {"id": 3, "class": "fruit", "bbox": [1300, 10, 1400, 50], "depth": 0.5}
    problem = reconstruct(scene(obj), CAM).problem(3)
    assert problem is not None and problem.code == "bad_camera" and "1280x720" in problem.reason


@pytest.mark.parametrize(
    ("obj", "error"),
    [({"id": "1", "class": "fruit", "bbox": [0, 0, 1, 1]}, SceneError),
     ({"id": 1, "class": "fruit", "bbox": [5, 5, 1, 1]}, SceneError),
     ({"id": 1, "class": "fruit", "bbox": [0, 0, 1]}, SceneError),
     ({"id": 1, "class": "fruit", "bbox": [0, 0, 10, 10], "depth": "far"}, DepthError),
     ({"id": 1, "class": "fruit", "bbox": [0, 0, 10, 10], "center_3d": [1, 2]}, DepthError)],
)
def test_malformed_objects_raise_input_errors(obj: dict, error: type) -> None:
    with pytest.raises(error) as info:
        reconstruct(scene(obj), CAM)
    assert "\n" not in info.value.one_line()


def test_stem_segment_follows_the_long_box_side() -> None:
    stem = {"id": 4, "class": "stem", "bbox": [630, 100, 650, 600], "depth": 1.0}
    placed = reconstruct(scene(stem), CAM).get(4)
    assert placed is not None and placed.rigid
    seg = np.asarray(placed.segment_base)
    axis = seg[1] - seg[0]
    assert abs(axis[1]) > 0.5 and abs(axis[0]) < 1e-9  # vertical in the image: camera y
    # shortened by the radius at both ends: (500 - 20) px at 1 m
    assert np.linalg.norm(axis) == pytest.approx(480 / 915.0)


def test_a_stem_cut_by_the_image_edge_goes_on_beyond_it() -> None:
    """A forearm above the image met the part of a stem the image does not show (RB-Y1, seed 1,
    t0054: 372 N at 24 px above the top edge); the capsule goes on past each edge that cuts its
    box, and only there."""
    inside = {"id": 4, "class": "stem", "bbox": [630, 100, 650, 600], "depth": 1.0}
    top = {"id": 5, "class": "stem", "bbox": [630, 0, 650, 600], "depth": 1.0}
    both = {"id": 6, "class": "stem", "bbox": [630, 0, 650, 720], "depth": 1.0}
    pedicel = {"id": 7, "class": "pedicel", "bbox": [630, 0, 650, 600], "depth": 1.0}
    geo = reconstruct(scene(inside, top, both, pedicel), CAM)

    def seg(i: int) -> np.ndarray:
        placed = geo.get(i)
        assert placed is not None
        return np.asarray(placed.segment_base)

    assert np.linalg.norm(seg(4)[1] - seg(4)[0]) == pytest.approx(480 / 915.0)  # not cut: as it was
    short = (600 - 20) / 915.0  # the box from the top edge, less the radius at both ends
    assert np.linalg.norm(seg(5)[1] - seg(5)[0]) == pytest.approx(short + STEM_BEYOND_IMAGE_M, abs=1e-3)
    # its top end: 100 px higher than the uncut stem's (camera -y), then carried on up
    assert seg(5)[0][1] == pytest.approx(seg(4)[0][1] - 100 / 915.0 - STEM_BEYOND_IMAGE_M, abs=1e-3)
    assert np.allclose(seg(5)[1], seg(4)[1])  # its lower end stays where the image shows it
    assert np.linalg.norm(seg(6)[1] - seg(6)[0]) == pytest.approx(700 / 915.0 + 2 * STEM_BEYOND_IMAGE_M,
                                                                  abs=1e-3)
    assert np.linalg.norm(seg(7)[1] - seg(7)[0]) == pytest.approx(short, abs=1e-3)  # stems only


def test_rigidity_mirrors_the_ontology() -> None:
    yaml = pytest.importorskip("yaml")
    path = ROOT / "ontology" / "greenhouse.yaml"
    if not path.is_file():
        pytest.skip("ontology/greenhouse.yaml not present")
    mapping = yaml.safe_load(path.read_text())["rigidity_from_class"]
    assert {c for c, r in mapping.items() if r == "rigid"} == set(RIGID_CLASSES)
    assert {c for c, r in mapping.items() if r == "flexible"} == set(FLEXIBLE_CLASSES)
    placed = reconstruct(scene({"id": 1, "class": "leaf", "bbox": [0, 0, 9, 9], "depth": 1}), CAM)
    assert placed.objects[0].rigid is False


def test_an_admitted_scene_is_placed_like_its_json(tmp_path: Path) -> None:
    """reconstruct_scene reads the typed Scene (ids, classes, boxes checked when it was built)
    and its depth extras; it places every object exactly as reconstruct does on the JSON."""
    np.save(tmp_path / "depth.npy", np.full((720, 1280), 0.8))
    raw = scene({"id": 1, "class": "fruit", "bbox": [600, 320, 680, 400], "depth": 0.5},
                {"id": 2, "class": "leaf", "bbox": [500, 300, 560, 380], "center_3d": [0.1, 0.0, 0.6]},
                {"id": 3, "class": "stem", "bbox": [640, 100, 650, 300]},
                {"id": 4, "class": "fruit", "bbox": [0, 0, 10, 10], "depth": 0.0},
                scene_id="s", depth_image="depth.npy")
    typed = reconstruct_scene(scene_from_json(raw), CAM, tmp_path)
    plain = reconstruct(raw, CAM, tmp_path)
    assert typed.problems == plain.problems and [p.object_id for p in typed.problems] == [4]
    assert [o.object_id for o in typed.objects] == [o.object_id for o in plain.objects] == [1, 2, 3]
    for a, b in zip(typed.objects, plain.objects, strict=True):
        assert (a.cls, a.depth_source, a.bbox_px) == (b.cls, b.depth_source, b.bbox_px)
        assert np.array_equal(a.p_base, b.p_base) and np.array_equal(a.segment_base, b.segment_base)
