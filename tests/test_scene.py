"""The scene graph at the boundary: accepted input, kept extras, and every kind of bad input."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.errors import AgrilogicError, InputError, SceneError, UnknownTokenError
from agrilogic.scene import load_scene, read_json, scene_from_json

BROKEN = Path(__file__).resolve().parent / "fixtures" / "broken"


def test_issue_example_loads(b: SimpleNamespace) -> None:
    raw = {
        "scene_id": "demo-001",
        "objects": [
            {
                "id": 1,
                "class": "fruit",
                "bbox": [612, 300, 680, 366],
                "score": 0.94,
                "attributes": ["red"],
            },
            {"id": 2, "class": "leaf", "bbox": [590, 280, 720, 350], "score": 0.88},
        ],
        "relations": [{"subject": 1, "predicate": "occluded", "object": 2, "score": 0.71}],
    }
    s = scene_from_json(raw)
    assert s.scene_id == "demo-001"
    assert [o.id for o in s.objects] == [1, 2]
    assert s.object(1).cls == "fruit"
    assert s.object(1).bbox_px == (612.0, 300.0, 680.0, 366.0)
    assert s.object(1).attributes == ("red",)
    assert s.object(2).attributes == ()
    assert s.relations[0].subject == 1 and s.relations[0].object == 2
    assert s.relations[0].predicate == "occluded"
    assert s.relations[0].score == pytest.approx(0.71)


def test_optional_fields_default(b: SimpleNamespace) -> None:
    s = scene_from_json(
        {
            "objects": [
                {"id": 3, "class": "stem", "bbox": [0, 0, 5, 5]},
                {"id": 4, "class": "leaf", "bbox": [0, 0, 5, 5]},
            ],
            "relations": [{"subject": 3, "predicate": "near", "object": 4}],
        },
        source="dir/my_scene.json",
    )
    assert s.object(3).score == 1.0
    assert s.object(3).attributes == ()
    assert s.relations[0].score == 1.0
    assert s.scene_id == "my_scene"  # defaults to the file stem


def test_relations_key_optional() -> None:
    s = scene_from_json({"scene_id": "x", "objects": []})
    assert s.objects == () and s.relations == ()


def test_extra_keys_are_kept(b: SimpleNamespace) -> None:
    camera = {"width": 1280, "height": 720, "fx": 900.0, "fy": 900.0, "cx": 640.0, "cy": 360.0}
    raw = b.scene(
        [b.obj(1, "fruit", attrs=["red"], depth=0.55, center_3d=[0.1, 0.2, 0.55]), b.leaf(2)],
        [b.rel(1, "occluded", 2)],
        image="img/0001.png",
        camera=camera,
    )
    s = scene_from_json(raw)
    assert s.extras["image"] == "img/0001.png"
    assert s.extras["camera"] == camera
    assert s.object(1).extras["depth"] == 0.55
    assert list(s.object(1).extras["center_3d"]) == [0.1, 0.2, 0.55]
    back = s.to_json()
    assert back["image"] == "img/0001.png" and back["camera"] == camera
    assert back["objects"][0]["depth"] == 0.55
    assert scene_from_json(back) == s  # the round trip gives the same scene


def test_scene_is_immutable(b: SimpleNamespace) -> None:
    s = scene_from_json(b.scene([b.fruit(1, "red")], image="a.png"))
    with pytest.raises(TypeError):
        s.extras["image"] = "b.png"  # type: ignore[index]


def test_duplicate_attribute_tokens_collapse(b: SimpleNamespace) -> None:
    s = scene_from_json(b.scene([b.obj(1, "fruit", attrs=["red", "red", "ripe"])]))
    assert s.object(1).attributes == ("red", "ripe")


def test_colour_on_a_leaf_is_accepted(b: SimpleNamespace) -> None:
    s = scene_from_json(b.scene([b.obj(1, "leaf", attrs=["green"])]))
    assert s.object(1).attributes == ("green",)


def test_object_id_lookup_raises_keyerror(b: SimpleNamespace) -> None:
    s = scene_from_json(b.scene([b.fruit(1)]))
    with pytest.raises(KeyError):
        s.object(2)


# ---------------------------------------------------------------------------
# Bad input: one typed error that names the place and the token
# ---------------------------------------------------------------------------
BAD = [
    ("malformed.json", InputError, ["malformed JSON", ":3:"]),
    ("unknown_class.json", UnknownTokenError, ["'cucumber'", "objects[1].class", "fruit"]),
    ("unknown_attribute.json", UnknownTokenError, ["'purple'", "objects[0].attributes[0]"]),
    (
        "unknown_predicate.json",
        UnknownTokenError,
        ["'hidden_by'", "relations[0].predicate", "occluded"],
    ),
    ("duplicate_ids.json", SceneError, ["duplicate object id 1", "objects[1]"]),
    ("relation_missing_id.json", SceneError, ["relations[0]", "7"]),
    ("nan_bbox.json", SceneError, ["objects[0].bbox", "non-finite"]),
    ("infinite_bbox.json", SceneError, ["objects[0].bbox"]),
    ("negative_bbox.json", SceneError, ["objects[0].bbox", "negative"]),
    ("inverted_bbox.json", SceneError, ["objects[0].bbox", "x2 > x1"]),
    ("short_bbox.json", SceneError, ["objects[0].bbox"]),
    ("score_out_of_range.json", SceneError, ["objects[0]", "1.5"]),
    ("nan_score.json", SceneError, ["objects[0]", "score"]),
    ("not_an_object.json", SceneError, ["JSON object"]),
    ("no_objects.json", SceneError, ["objects"]),
    ("missing_class.json", SceneError, ["objects[0]", "'class'"]),
    ("string_id.json", SceneError, ["objects[0]", "id"]),
    ("rigidity_given.json", SceneError, ["'rigid'", "derived"]),
    ("contradictory_ripeness.json", SceneError, ["contradictory ripeness"]),
    ("ripeness_on_leaf.json", SceneError, ["'ripe'", "leaf"]),
    ("self_relation.json", SceneError, ["relations[0]", "itself"]),
    ("relation_extra_key.json", SceneError, ["relations[0]", "'confidence'"]),
    # hostile input (issue #16): free text that would reach the ASP program, numbers out of range, depth
    ("scene_id_newline_atoms.json", SceneError, ["scene_id: must be 1-128 characters", "'x\\nobj(99,fruit)."]),
    ("scene_id_include.json", SceneError, ["scene_id", "#include"]),
    ("scene_id_include_inline.json", SceneError, ["scene_id", "A-Z a-z 0-9 _ . : + -"]),
    ("scene_id_script.json", SceneError, ["scene_id", "#script"]),
    ("scene_id_nul.json", SceneError, ["scene.scene_id", "NUL character (U+0000)"]),
    ("scene_id_too_long.json", SceneError, ["scene_id", "1-128 characters", "..."]),
    ("scene_id_empty.json", SceneError, ["scene_id", "got ''"]),
    ("scene_id_not_string.json", SceneError, ["scene_id", "got 17"]),
    ("scene_id_dotdot.json", SceneError, ["scene_id", "starting with a letter, digit or _"]),
    ("nul_in_extra.json", SceneError, ["scene.image", "NUL character"]),
    ("control_in_key.json", SceneError, ["scene['note\\x07'] (key)", "control character (U+0007)"]),
    ("lone_surrogate.json", SceneError, ["scene.image", "lone surrogate (U+D800)"]),
    ("huge_id.json", InputError, ["more than 4,300 digits"]),
    ("big_id.json", SceneError, ["objects[0]", "32-bit", "1180591620717411303424"]),
    ("huge_bbox_int.json", SceneError, ["objects[0].bbox", "above 32767 px"]),
    ("huge_score_int.json", SceneError, ["objects[0]", "score must be a number in [0, 1]"]),
    ("deep_nesting.json", InputError, ["nested deeper than 32 levels"]),
    ("deep_nesting_33.json", InputError, ["nested deeper than 32 levels"]),
]


@pytest.mark.parametrize(("name", "error", "fragments"), BAD, ids=[x[0] for x in BAD])
def test_broken_scene_fixture(name: str, error: type[Exception], fragments: list[str]) -> None:
    path = BROKEN / name
    with pytest.raises(error) as info:
        load_scene(path)
    assert isinstance(info.value, AgrilogicError)
    line = info.value.one_line()  # type: ignore[attr-defined]
    assert "\n" not in line
    assert str(path) in line  # names the file
    for frag in fragments:
        assert frag in line, (frag, line)


def test_every_broken_scene_fixture_is_listed() -> None:
    listed = {name for name, _, _ in BAD}
    on_disk = {p.name for p in BROKEN.glob("*.json") if not p.name.startswith("plan_")}
    assert on_disk == listed


@pytest.mark.parametrize(
    ("objects", "fragment"),
    [
        ([{"id": True, "class": "fruit", "bbox": [0, 0, 1, 1]}], "id must be an integer"),
        ([{"id": 1.0, "class": "fruit", "bbox": [0, 0, 1, 1]}], "id must be an integer"),
        ([{"id": 1, "class": "fruit", "bbox": [0, 0, 1, "2"]}], "bbox"),
        ([{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "score": True}], "score"),
        ([{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "score": -0.1}], "score"),
        ([{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "attributes": "red"}], "attributes"),
        (
            [{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "attributes": ["red", "green"]}],
            "colour",
        ),
        (
            [{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "attributes": ["ripe", "unripe"]}],
            "ripeness",
        ),
        (
            [{"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1], "attributes": ["green", "ripe"]}],
            "ripeness",
        ),
        ([{"id": 1, "class": "leaf", "bbox": [0, 0, 1, 1], "attributes": ["flexible"]}], "derived"),
        ([{"id": 1, "class": 7, "bbox": [0, 0, 1, 1]}], "class"),
        (["not an object"], "JSON object"),
    ],
)
def test_bad_objects(objects: list[object], fragment: str) -> None:
    with pytest.raises((SceneError, UnknownTokenError)) as info:
        scene_from_json({"scene_id": "x", "objects": objects}, "s.json")
    assert fragment in str(info.value)
    assert "s.json: objects[0]" in str(info.value)


@pytest.mark.parametrize(
    ("relations", "fragment"),
    [
        ("nope", "'relations' must be a list"),
        ([{"subject": 1, "predicate": "near"}], "'object'"),
        ([{"subject": "1", "predicate": "near", "object": 2}], "subject must be an integer"),
        ([{"subject": 1, "predicate": "near", "object": 2, "score": 2}], "score"),
        ([{"subject": 3, "predicate": "near", "object": 2}], "subject 3"),
        ([7], "JSON object"),
    ],
)
def test_bad_relations(relations: object, fragment: str) -> None:
    raw = {
        "scene_id": "x",
        "objects": [
            {"id": 1, "class": "fruit", "bbox": [0, 0, 1, 1]},
            {"id": 2, "class": "leaf", "bbox": [0, 0, 1, 1]},
        ],
        "relations": relations,
    }
    with pytest.raises(SceneError) as info:
        scene_from_json(raw, "s.json")
    assert fragment in str(info.value)


@pytest.mark.parametrize("scene_id", ["", 5, None])
def test_bad_scene_id(scene_id: object) -> None:
    with pytest.raises(SceneError):
        scene_from_json({"scene_id": scene_id, "objects": []})


@pytest.mark.parametrize("mark", ["yes", 1, None, [True]])
def test_a_ground_truth_mark_must_be_a_boolean(mark: object) -> None:
    with pytest.raises(SceneError, match="ground_truth: must be true or false"):
        scene_from_json({"objects": [], "ground_truth": mark}, "s.json")


def test_a_scene_declares_itself_ground_truth() -> None:
    assert scene_from_json({"objects": [], "ground_truth": True}).ground_truth
    assert not scene_from_json({"objects": [], "ground_truth": False}).ground_truth
    assert not scene_from_json({"objects": []}).ground_truth


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError) as info:
        load_scene(tmp_path / "nope.json")
    assert "not found" in str(info.value)


def test_read_json_reports_line_and_column(tmp_path: Path) -> None:
    p = tmp_path / "x.json"
    p.write_text('{\n  "a": 1,\n  "b": \n}\n')
    with pytest.raises(InputError) as info:
        read_json(p)
    assert f"{p}:4:1" in str(info.value)


def test_non_utf8_file(tmp_path: Path) -> None:
    p = tmp_path / "x.json"
    p.write_bytes(b'{"scene_id": "\xff"}')
    with pytest.raises(InputError):
        load_scene(p)


def test_examples_load() -> None:
    root = Path(__file__).resolve().parents[1] / "examples"
    scenes = [p for p in sorted(root.glob("*.json")) if not p.name.endswith(".plan.json")]
    assert len(scenes) >= 5
    for p in scenes:
        s = load_scene(p)
        assert s.scene_id == json.loads(p.read_text())["scene_id"]


def test_fig4_example_is_the_papers_case() -> None:
    """Fig. 4: a ripe fruit occluded by a leaf."""
    s = load_scene(Path(__file__).resolve().parents[1] / "examples" / "fig4_leaf_occlusion.json")
    ripe = [o for o in s.objects if o.cls == "fruit" and "red" in o.attributes]
    assert ripe
    leaves = {o.id for o in s.objects if o.cls == "leaf"}
    assert any(r.predicate == "occluded" and r.subject == ripe[0].id and r.object in leaves for r in s.relations)


def test_ids_beyond_32_bit_are_rejected_or_kept(b: SimpleNamespace, planner: object) -> None:
    big = 2**32 + 5
    raw = b.scene([b.fruit(big, "red")])
    try:
        s = scene_from_json(raw)
    except SceneError:
        return  # rejecting the id at the boundary is fine
    from agrilogic.facts import build_facts

    result = planner.plan(build_facts(s))  # type: ignore[attr-defined]
    assert result.plan.target_id == big
