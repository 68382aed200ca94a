"""g(.) (Eq. 19): the closed FACT set, its derived attributes, integer atoms and determinism."""

from __future__ import annotations

import json
import os
import random
import re
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import clingo
import pytest

from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import load_scene, scene_from_json

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"
EXAMPLE_SCENES = sorted(p for p in (ROOT / "examples").glob("*.json") if not p.name.endswith(".plan.json"))
GATED = Path(__file__).resolve().parent / "fixtures" / "gated.json"
#: The core examples with golden FACT files (other stages add their own examples; a new
#: example gets golden files by adding it here and running with AGRILOGIC_REGEN_GOLDEN=1).
CORE_EXAMPLES = [
    "fig4_leaf_occlusion",
    "harvest_rigid_stem",
    "idle_nothing",
    "prune_foliage",
    "thin_cluster",
]
#: (golden stem, scene file, extra CLI args)
GOLDEN_CASES = [(s, ROOT / "examples" / f"{s}.json", []) for s in CORE_EXAMPLES] + [
    ("gated_k2", GATED, ["--k-rel", "2"])
]
FORMATS = {"asp": "lp", "text": "txt", "json": "json"}


def _attrs(facts: object, i: int) -> set[str]:
    return set(facts.object(i).attributes)  # type: ignore[attr-defined]


# ---------------------------------------------------------------------------
# Derived attributes (Eqs. 16-17)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("cls", "given", "expected"),
    [
        ("fruit", ["red"], {"red", "ripe", "rigid"}),
        ("fruit", ["green"], {"green", "unripe", "rigid"}),
        ("fruit", ["yellow"], {"yellow", "unripe", "rigid"}),
        ("fruit", ["ripe"], {"ripe", "rigid"}),
        ("fruit", ["unripe"], {"unripe", "rigid"}),
        ("fruit", ["red", "ripe"], {"red", "ripe", "rigid"}),
        ("fruit", [], {"rigid"}),
        ("leaf", [], {"flexible"}),
        ("leaf", ["red"], {"red", "flexible"}),  # ripeness is for fruit only
        ("leaf", ["green"], {"green", "flexible"}),
        ("stem", [], {"rigid"}),
        ("stem", ["green"], {"green", "rigid"}),
        ("pedicel", ["yellow"], {"yellow", "rigid"}),
    ],
)
def test_derived_attributes(b: SimpleNamespace, cls: str, given: list[str], expected: set[str]) -> None:
    facts = b.facts_of(b.scene([b.obj(1, cls, attrs=given)]))
    assert _attrs(facts, 1) == expected
    for a in expected:
        assert f"attr(1,{a})" in facts.atoms()


def test_atoms_shapes_and_integers(b: SimpleNamespace) -> None:
    raw = b.scene(
        [
            b.obj(4, "fruit", bbox=[10.4, 20.6, 30.5, 41.2], score=0.9376, attrs=["red"]),
            b.leaf(9, bbox=[0, 0, 5, 5]),
        ],
        [b.rel(4, "occluded", 9, 0.7149)],
    )
    facts = b.facts_of(raw)
    atoms = facts.atoms()
    assert "obj(4,fruit)" in atoms and "obj(9,leaf)" in atoms
    assert "score(4,938)" in atoms and "score(9,1000)" in atoms
    assert "rel(4,occluded,9)" in atoms
    assert "rel_score(4,occluded,9,715)" in atoms
    box = next(a for a in atoms if a.startswith("box(4,"))
    assert re.fullmatch(r"box\(4,\d+,\d+,\d+,\d+\)", box)
    x1, y1, x2, y2 = (int(v) for v in box[4:-1].split(",")[1:])
    assert (x1, y1, x2, y2) == (10, 21, round(30.5), 41)
    # every number in every atom is an integer
    for a in atoms:
        for num in re.findall(r"[-\d.]+(?=[,)])", a):
            assert re.fullmatch(r"-?\d+", num), a


def test_fact_program_parses_and_grounds(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(1, "red"), b.leaf(2)], [b.rel(1, "occluded", 2)]))
    ctl = clingo.Control(["--warn=none"])
    ctl.add("base", [], facts.to_asp())
    ctl.ground([("base", [])])
    seen: list[str] = []
    ctl.solve(on_model=lambda m: seen.extend(str(s) for s in m.symbols(atoms=True)))
    assert set(seen) == set(facts.atoms())


def test_to_asp_layout(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(2, "green"), b.fruit(1, "red")], [b.rel(2, "near", 1)], scene_id="s-1"))
    text = facts.to_asp()
    lines = text.splitlines()
    assert lines[0].startswith("% FACTs of scene s-1: 2 objects, 1 relations")
    assert all(line.endswith(".") for line in lines[1:])
    assert text.endswith("\n")
    assert lines[1:] == [f"{a}." for a in facts.atoms()]
    # objects in id order, then relations
    assert lines[1] == "obj(1,fruit)."
    assert [ln for ln in lines if ln.startswith("obj(")] == ["obj(1,fruit).", "obj(2,fruit)."]
    assert lines[-2:] == ["rel(2,near,1).", "rel_score(2,near,1,1000)."]


def test_to_text_is_compact(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(1, "red"), b.leaf(2)], [b.rel(1, "occluded", 2)], scene_id="s"))
    assert facts.to_text() == (
        "scene s\n"
        "1 fruit red rigid ripe\n"
        "2 leaf flexible\n"
        "occluded: 1>2\n"
    )


def test_to_text_groups_relations_by_predicate_and_subject(b: SimpleNamespace) -> None:
    objs = [b.fruit(1, "red"), b.leaf(2), b.leaf(3), b.fruit(4, "green")]
    rels = [b.rel(4, "near", 1), b.rel(1, "occluded", 3), b.rel(1, "near", 4), b.rel(1, "occluded", 2),
            b.rel(4, "occluded", 2)]
    facts = b.facts_of(b.scene(objs, rels, scene_id="g"))
    lines = facts.to_text().splitlines()
    assert lines[-2:] == ["near: 1>4 4>1", "occluded: 1>2,3 4>2"]
    # lossless: every relation can be read back from the text
    back = {(int(s), line.split(":")[0], int(o)) for line in lines[-2:]
            for s, objs_ in (pair.split(">") for pair in line.split(": ")[1].split()) for o in objs_.split(",")}
    assert back == {(r.subject, r.predicate, r.object) for r in facts.relations}


def test_ids_are_the_scenes_own(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(42, "red"), b.leaf(7), b.obj(1000, "stem")], [b.rel(42, "occluded", 7)]))
    assert facts.object_ids == (7, 42, 1000)
    assert "rel(42,occluded,7)" in facts.atoms()


def test_gates_feed_the_facts(b: SimpleNamespace) -> None:
    raw = b.scene([b.fruit(1, "red", score=0.9), b.leaf(2, score=0.01)], [b.rel(1, "occluded", 2)])
    facts = b.facts_of(raw)
    assert facts.object_ids == (1,)
    assert facts.relations == ()
    assert {d.reason for d in facts.gates.dropped} == {"below_tau_det", "dangling"}
    assert facts.to_json()["gates"]["dropped"]
    # the same scene through a looser gate
    assert b.facts_of(raw, tau_det=0.0).object_ids == (1, 2)


def test_factset_keeps_admitted_scene_extras(b: SimpleNamespace) -> None:
    raw = b.scene([b.obj(1, "fruit", attrs=["red"], depth=0.4)], camera={"fx": 600.0})
    facts = b.facts_of(raw)
    assert facts.scene.extras["camera"] == {"fx": 600.0}
    assert facts.scene.objects[0].extras["depth"] == 0.4


def test_json_format(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(1, "red", score=0.5)], [], scene_id="j"))
    js = facts.to_json()
    assert set(js) == {"scene_id", "objects", "relations", "gates"}
    assert js["objects"] == [
        {
            "id": 1,
            "class": "fruit",
            "attributes": ["red", "rigid", "ripe"],
            "score_permille": 500,
            "box_px": [0, 0, 10, 10],
        }
    ]


# ---------------------------------------------------------------------------
# Determinism
# ---------------------------------------------------------------------------
def _all_formats(facts: object) -> tuple[str, str, str]:
    return (
        facts.to_asp(),
        facts.to_text(),  # type: ignore[attr-defined]
        json.dumps(facts.to_json(), indent=2),
    )  # type: ignore[attr-defined]


@pytest.mark.parametrize("path", [*EXAMPLE_SCENES, GATED], ids=lambda p: p.stem)
def test_shuffled_input_gives_byte_identical_output(path: Path) -> None:
    raw = json.loads(path.read_text())
    gates = AdmissionConfig(k_rel=2) if path == GATED else AdmissionConfig()
    want = _all_formats(build_facts(scene_from_json(raw, str(path)), gates))
    rng = random.Random(7)
    for _ in range(5):
        shuffled = dict(raw)
        shuffled["objects"] = rng.sample(raw["objects"], len(raw["objects"]))
        shuffled["relations"] = rng.sample(raw["relations"], len(raw["relations"]))
        for o in shuffled["objects"]:
            if "attributes" in o:
                o["attributes"] = o["attributes"][::-1]
        got = _all_formats(build_facts(scene_from_json(shuffled, str(path)), gates))
        assert got == want


def test_same_input_same_output_twice(b: SimpleNamespace) -> None:
    raw = b.scene(
        [b.fruit(3, "red"), b.leaf(1), b.leaf(2)],
        [b.rel(3, "occluded", 1), b.rel(3, "occluded", 2)],
    )
    assert _all_formats(b.facts_of(raw)) == _all_formats(b.facts_of(raw))


# ---------------------------------------------------------------------------
# Golden files (regenerate with AGRILOGIC_REGEN_GOLDEN=1 after checking the diff by hand)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize(("stem", "path", "extra"), GOLDEN_CASES, ids=[c[0] for c in GOLDEN_CASES])
def test_golden_facts(cli: Callable[..., SimpleNamespace], stem: str, path: Path, extra: list[str], fmt: str) -> None:
    res = cli("facts", path, "--format", fmt, *extra)
    assert res.rc == 0
    golden = GOLDEN / f"{stem}.facts.{FORMATS[fmt]}"
    if os.environ.get("AGRILOGIC_REGEN_GOLDEN"):
        golden.write_text(res.out, encoding="utf-8")
    assert res.out == golden.read_text(encoding="utf-8")


def test_golden_files_are_all_used() -> None:
    stems = {c[0] for c in GOLDEN_CASES}
    on_disk = {p.name.split(".facts.")[0] for p in GOLDEN.glob("*.facts.*")}
    assert on_disk == stems
    for stem in stems:
        for ext in FORMATS.values():
            assert (GOLDEN / f"{stem}.facts.{ext}").is_file()


def test_golden_fig4_content() -> None:
    """The paper's Fig. 4 FACTs, checked by hand once: ripe fruit 1 occluded by flexible leaf 2."""
    text = (GOLDEN / "fig4_leaf_occlusion.facts.lp").read_text()
    for atom in (
        "obj(1,fruit).",
        "attr(1,ripe).",
        "attr(1,red).",
        "attr(1,rigid).",
        "obj(2,leaf).",
        "attr(2,flexible).",
        "rel(1,occluded,2).",
        "rel_score(1,occluded,2,710).",
        "score(1,940).",
        "box(1,612,300,680,366).",
        "attr(5,unripe).",
        "attr(4,rigid).",
    ):
        assert atom in text.splitlines()
    assert "attr(2,rigid)." not in text


def test_gated_golden_reports_drops() -> None:
    text = (GOLDEN / "gated_k2.facts.lp").read_text()
    assert "% gate dropped object (12,): below_tau_det" in text
    assert "over_k_rel" in text and "pair_duplicate" in text and "dangling" in text
    assert "obj(12," not in text
    assert load_scene(GATED).extras["image"] == "frames/gated.png"
