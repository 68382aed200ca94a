"""The deterministic re-encoding g(.) (Eq. 19): an admitted scene -> a closed FACT set.

Atoms (all written in sorted order, so the same input gives byte-identical output):

- ``obj(I,Class)``                          object facts
- ``attr(I,A)``                             stated attributes plus derived ripeness (Eq. 16)
                                            and rigidity (Eq. 17)
- ``rel(I,R,J)``                            subject-centric relations
- ``score(I,P)`` / ``rel_score(I,R,J,P)``   detector / relation confidence in permille
- ``box(I,X1,Y1,X2,Y2)``                    the box in whole pixels (rounded)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from clingo import ast

from agrilogic.gates import AdmissionConfig, GateReport, admit
from agrilogic.jsonio import JsonObject, as_object
from agrilogic.ontology import Ontology
from agrilogic.scene import Scene, SceneObject, check_scene_id


def _permille(score: float) -> int:
    return int(round(score * 1000))


@dataclass(frozen=True)
class ObjectFact:
    id: int
    cls: str
    attributes: tuple[str, ...]  # sorted, stated + derived
    score_permille: int
    box_px: tuple[int, int, int, int]


@dataclass(frozen=True)
class RelationFact:
    subject: int
    predicate: str
    object: int
    score_permille: int


@dataclass(frozen=True)
class FactSet:
    """The closed FACT set F of one scene, with the gate report that produced it."""

    scene_id: str
    objects: tuple[ObjectFact, ...]  # sorted by id
    relations: tuple[RelationFact, ...]  # sorted by (subject, predicate, object)
    gates: GateReport

    def __post_init__(self) -> None:
        check_scene_id(self.scene_id, "FACT set: scene_id")  # it is printed into to_asp()'s header comment

    @property
    def object_ids(self) -> tuple[int, ...]:
        return tuple(o.id for o in self.objects)

    @property
    def scene(self) -> Scene:
        """The admitted scene (extras such as camera and depth included)."""
        return self.gates.scene

    def object(self, object_id: int) -> ObjectFact | None:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        return None

    def atoms(self) -> tuple[str, ...]:
        """Every FACT atom as text, in the canonical order (objects, then relations)."""
        out: list[str] = []
        for o in self.objects:
            out.append(f"obj({o.id},{o.cls})")
            out.extend(f"attr({o.id},{a})" for a in o.attributes)
            out.append(f"score({o.id},{o.score_permille})")
            out.append("box({},{},{},{},{})".format(o.id, *o.box_px))
        for r in self.relations:
            out.append(f"rel({r.subject},{r.predicate},{r.object})")
            out.append(f"rel_score({r.subject},{r.predicate},{r.object},{r.score_permille})")
        return tuple(out)

    @cached_property
    def statements(self) -> tuple[ast.AST, ...]:
        """The FACT program parsed once into clingo AST statements (cheap to add to each solve).

        Only the atoms are parsed: no text of the scene (its id, its extras) is part of the program.
        """
        return parse_program("".join(f"{a}.\n" for a in self.atoms()))

    def to_asp(self) -> str:
        """The FACT set as an ASP program, one atom per line."""
        head = f"% FACTs of scene {self.scene_id}: {len(self.objects)} objects, {len(self.relations)} relations\n"
        return head + "".join(f"{a}.\n" for a in self.atoms())

    def to_text(self) -> str:
        """Compact serialisation x = ser(F, C) for prompts (Sec. 3.3): ids, classes, attribute
        and predicate tokens, nothing else.

        One line per object (``id class attribute...``), then one line per predicate listing
        its relations grouped by subject: ``occluded: 21>22,23 24>25`` stands for
        rel(21,occluded,22), rel(21,occluded,23) and rel(24,occluded,25). Lossless and
        deterministic (objects in id order, predicates alphabetical, subjects and objects in id
        order); about
        half the tokens of one atom per line, which is what a CPU language model pays for.
        """
        lines = [f"scene {self.scene_id}"]
        lines.extend(" ".join((str(o.id), o.cls, *o.attributes)) for o in self.objects)
        grouped: dict[str, dict[int, list[int]]] = {}
        for r in self.relations:
            grouped.setdefault(r.predicate, {}).setdefault(r.subject, []).append(r.object)
        for predicate, by_subject in sorted(grouped.items()):
            pairs = " ".join(f"{s}>{','.join(map(str, objs))}" for s, objs in by_subject.items())
            lines.append(f"{predicate}: {pairs}")
        return "\n".join(lines) + "\n"

    def to_json(self) -> JsonObject:
        return {
            "scene_id": self.scene_id,
            "objects": [
                {"id": o.id, "class": o.cls, "attributes": list(o.attributes),
                 "score_permille": o.score_permille, "box_px": list(o.box_px)}
                for o in self.objects
            ],
            "relations": [
                {"subject": r.subject, "predicate": r.predicate, "object": r.object,
                 "score_permille": r.score_permille}
                for r in self.relations
            ],
            "gates": as_object(self.gates.to_json()),
        }


def parse_program(text: str) -> tuple[ast.AST, ...]:
    """Parse ASP text into AST statements."""
    out: list[ast.AST] = []
    ast.parse_string(text, out.append)
    return tuple(out)


def _object_fact(obj: SceneObject, onto: Ontology) -> ObjectFact:
    attrs = set(obj.attributes)
    attrs.add(onto.rigidity(obj.cls))  # Eq. (17)
    for token in obj.attributes:
        if onto.kind_of(token) == "colour":
            ripe = onto.ripeness(obj.cls, token)  # Eq. (16)
            if ripe:
                attrs.add(ripe)
    box = tuple(int(round(v)) for v in obj.bbox_px)
    return ObjectFact(obj.id, obj.cls, tuple(sorted(attrs)), _permille(obj.score), box)  # type: ignore[arg-type]


def build_facts(scene: Scene, gates: AdmissionConfig | None = None, onto: Ontology | None = None) -> FactSet:
    """g(.): admit the scene through the gates, then re-encode it as FACTs (Eq. 19)."""
    onto = onto or Ontology.load()
    report = admit(scene, gates, onto.relations)
    admitted = report.scene
    objects = tuple(sorted((_object_fact(o, onto) for o in admitted.objects), key=lambda o: o.id))
    relations = tuple(
        sorted(
            (RelationFact(r.subject, r.predicate, r.object, _permille(r.score)) for r in admitted.relations),
            key=lambda r: (r.subject, r.predicate, r.object),
        )
    )
    return FactSet(admitted.scene_id, objects, relations, report)
