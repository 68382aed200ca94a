"""The scene graph: the planner's only evidence, loaded and checked at the boundary.

A scene is JSON (schema: ``agrilogic/schemas/scene.schema.json``). Every token is
checked against the ontology; bad input raises :class:`~agrilogic.errors.SceneError`
or :class:`~agrilogic.errors.UnknownTokenError` naming the place it was found.
Extra keys (``image``, ``camera``, per-object ``depth`` / ``center_3d`` ...) are kept
untouched for later stages in ``extras``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, NotRequired, TypedDict, TypeGuard, TypeVar

from agrilogic import jsonio
from agrilogic.errors import InputError, SceneError
from agrilogic.ontology import Ontology

#: clingo integers are 32-bit: ids and box coordinates must stay well inside that range.
ID_MIN, ID_MAX = -(2**31), 2**31 - 1
#: Largest box coordinate [px]; keeps box areas below 2**31 in the rules.
MAX_COORD_PX = 32767
_OBJECT_KEYS = frozenset({"id", "class", "bbox", "score", "attributes"})
_RELATION_KEYS = frozenset({"subject", "predicate", "object", "score"})
_SCENE_KEYS = frozenset({"scene_id", "objects", "relations"})
#: The top-level key by which a scene declares itself ground truth (a boolean).
GROUND_TRUTH_KEY = "ground_truth"
#: The characters a scene_id may hold, and its length: it is printed into the FACT program's
#: header comment and the prompt, so it must never hold a newline, a quote or a ``#``.
SCENE_ID_CHARS = "A-Z a-z 0-9 _ . : + -"
SCENE_ID_MAX = 128
_SCENE_ID = re.compile(rf"[A-Za-z0-9_][A-Za-z0-9_.:+-]{{0,{SCENE_ID_MAX - 1}}}")


_V = TypeVar("_V")


class CameraJson(TypedDict):
    """A scene's ``camera`` block (kept in :attr:`Scene.extras`): intrinsics [px] and the optical frame's
    pose in the base B [4x4, m] (motion/camera.py:camera_from_scene reads and checks it)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: NotRequired[int]
    height: NotRequired[int]
    T_base_camera: NotRequired[list[list[float]]]


def _frozen(mapping: Mapping[str, _V]) -> Mapping[str, _V]:
    return MappingProxyType(dict(mapping))


@dataclass(frozen=True)
class SceneObject:
    """A detected node v_i: class omega_i, box b_i [px], detector score s_i^obj."""

    id: int
    cls: str
    bbox_px: tuple[float, float, float, float]
    score: float = 1.0
    attributes: tuple[str, ...] = ()
    extras: Mapping[str, Any] = field(default_factory=lambda: _frozen({}))


@dataclass(frozen=True)
class Relation:
    """A directed, subject-centric edge <subject, predicate, object> with score s_rel."""

    subject: int
    predicate: str
    object: int
    score: float = 1.0


@dataclass(frozen=True)
class Scene:
    """A checked scene graph G = (V, E) plus any extra keys for later stages."""

    scene_id: str
    objects: tuple[SceneObject, ...]
    relations: tuple[Relation, ...]
    extras: Mapping[str, Any] = field(default_factory=lambda: _frozen({}))
    source: str = "<scene>"

    def object(self, object_id: int) -> SceneObject:
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(object_id)

    @property
    def ground_truth(self) -> bool:
        """The scene declares itself ground truth (top-level ``"ground_truth": true``, as a
        simulator bundle's scene.json does): the admission gates keep all its relations."""
        return self.extras.get(GROUND_TRUTH_KEY) is True

    def to_json(self) -> dict[str, Any]:
        """The scene back as JSON (extras included), e.g. for later stages or logs."""
        out: dict[str, object] = {"scene_id": self.scene_id, **dict(self.extras)}
        out["objects"] = [
            {"id": o.id, "class": o.cls, "bbox": list(o.bbox_px), "score": o.score,
             "attributes": list(o.attributes), **dict(o.extras)}
            for o in self.objects
        ]
        out["relations"] = [
            {"subject": r.subject, "predicate": r.predicate, "object": r.object, "score": r.score}
            for r in self.relations
        ]
        return out


def check_scene_id(scene_id: object, where: str) -> str:
    """``scene_id`` when it is 1-128 characters of :data:`SCENE_ID_CHARS`, not starting with . : + -.

    Raises:
        SceneError: otherwise (the value is shown ASCII-escaped and cut to 60 characters).
    """
    if isinstance(scene_id, str) and _SCENE_ID.fullmatch(scene_id):
        return scene_id
    if isinstance(scene_id, str):
        shown = ascii(scene_id[:60]) + ("..." if len(scene_id) > 60 else "")
    else:
        shown = _short(scene_id)
    raise SceneError(where, f"must be 1-{SCENE_ID_MAX} characters from {SCENE_ID_CHARS}, "
                            f"starting with a letter, digit or _; got {shown}")


def scene_id_from_name(name: str) -> str:
    """A valid scene_id made from a file name (other characters become _), for scenes without one."""
    cleaned = re.sub(r"[^A-Za-z0-9_.:+-]", "_", name)[:SCENE_ID_MAX]
    cleaned = re.sub(r"^[.:+-]+", "", cleaned)
    return cleaned or "scene"


def _is_int(value: object) -> TypeGuard[int]:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _score(raw: Mapping[str, object], where: str) -> float:
    value = raw.get("score", 1.0)
    if not _is_number(value) or not 0.0 <= value <= 1.0:  # NaN and huge integers fail the range test
        raise SceneError(where, f"score must be a number in [0, 1], got {_short(value)}")
    return float(value)


def _bbox(raw: object, where: str) -> tuple[float, float, float, float]:
    if not isinstance(raw, list) or len(raw) != 4 or not all(_is_number(v) for v in raw):
        raise SceneError(where, f"bbox must be [x1, y1, x2, y2] numbers, got {raw!r}")
    if not all(math.isfinite(v) for v in raw if isinstance(v, float)):
        raise SceneError(where, f"bbox has a non-finite value: {raw!r}")
    if min(raw) < 0:
        raise SceneError(where, f"bbox has a negative coordinate: {_short(raw)}")
    if max(raw) > MAX_COORD_PX:  # compared before float(): a 400-digit integer would overflow it
        raise SceneError(where, f"bbox coordinate above {MAX_COORD_PX} px: {_short(raw)}")
    x1, y1, x2, y2 = (float(v) for v in raw)
    if x2 <= x1 or y2 <= y1:
        raise SceneError(where, f"bbox must have x2 > x1 and y2 > y1, got {raw!r}")
    return (x1, y1, x2, y2)


def _short(value: object, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _attributes(raw: object, cls: str, onto: Ontology, where: str) -> tuple[str, ...]:
    if raw is None:
        return ()
    if not isinstance(raw, list):
        raise SceneError(where, f"attributes must be a list of tokens, got {raw!r}")
    rigidity = dict(onto.attribute_kinds).get("rigidity", ())
    out: list[str] = []
    for k, token in enumerate(raw):
        at = f"{where}.attributes[{k}]"
        if token in rigidity:
            raise SceneError(at, f"{token!r} is not an input: rigidity is derived from the class (Eq. 17)")
        out.append(onto.require("attribute", token, at))
    colours = [t for t in out if onto.kind_of(t) == "colour"]
    stated = [t for t in out if onto.kind_of(t) == "ripeness"]
    implied = {ripe for c in colours if (ripe := onto.ripeness(cls, c)) is not None}
    if len(set(colours)) > 1:
        raise SceneError(where, f"more than one colour: {sorted(set(colours))}")
    if stated and cls not in onto.ripeness_classes:
        only = ", ".join(onto.ripeness_classes)
        raise SceneError(where, f"ripeness {stated[0]!r} given for a {cls} (only for {only})")
    if len(set(stated) | implied) > 1:
        raise SceneError(where, f"contradictory ripeness: {sorted(set(stated) | implied)} (Eq. 16)")
    return tuple(dict.fromkeys(out))


def _object(raw: object, k: int, onto: Ontology, src: str) -> SceneObject:
    where = f"{src}: objects[{k}]"
    if not isinstance(raw, dict):
        raise SceneError(where, "each object must be a JSON object")
    for key in ("id", "class", "bbox"):
        if key not in raw:
            raise SceneError(where, f"missing required key {key!r}")
    if not _is_int(raw["id"]) or not ID_MIN <= raw["id"] <= ID_MAX:
        raise SceneError(where, f"id must be an integer in the 32-bit range, got {_short(raw['id'])}")
    cls = onto.require("class", raw["class"], f"{where}.class")
    extras = {key: val for key, val in raw.items() if key not in _OBJECT_KEYS}
    return SceneObject(
        id=raw["id"], cls=cls, bbox_px=_bbox(raw["bbox"], f"{where}.bbox"),
        score=_score(raw, where), attributes=_attributes(raw.get("attributes"), cls, onto, where),
        extras=_frozen(extras),
    )


def _relation(raw: object, k: int, ids: set[int], onto: Ontology, src: str) -> Relation:
    where = f"{src}: relations[{k}]"
    if not isinstance(raw, dict):
        raise SceneError(where, "each relation must be a JSON object")
    for key in ("subject", "predicate", "object"):
        if key not in raw:
            raise SceneError(where, f"missing required key {key!r}")
    unknown = sorted(set(raw) - _RELATION_KEYS)
    if unknown:
        raise SceneError(where, f"unknown key {unknown[0]!r}")
    pred = onto.require("relation", raw["predicate"], f"{where}.predicate")
    for end in ("subject", "object"):
        if not _is_int(raw[end]):
            raise SceneError(where, f"{end} must be an integer id, got {_short(raw[end])}")
        if raw[end] not in ids:
            raise SceneError(where, f"{end} {_short(raw[end])} is not an object id in this scene")
    if raw["subject"] == raw["object"]:
        raise SceneError(where, f"relation from object {raw['subject']} to itself")
    return Relation(raw["subject"], pred, raw["object"], _score(raw, where))


def scene_from_json(raw: object, source: str = "<scene>", onto: Ontology | None = None) -> Scene:
    """Check a parsed JSON value and build a :class:`Scene`.

    Every string and key is checked first (no NUL, control character or lone surrogate;
    nesting at most :data:`agrilogic.jsonio.MAX_DEPTH`), then ``scene_id`` against
    :func:`check_scene_id`; without one, the file name stands in (:func:`scene_id_from_name`).

    Raises:
        SceneError / UnknownTokenError: naming the offending key, id or token.
    """
    onto = onto or Ontology.load()
    try:
        jsonio.check_value(raw, f"{source}: scene")
    except InputError as exc:
        raise SceneError(exc.where, exc.problem) from None
    if not isinstance(raw, dict):
        raise SceneError(source, "a scene must be a JSON object")
    if "objects" not in raw or not isinstance(raw["objects"], list):
        raise SceneError(source, "a scene needs an 'objects' list")
    relations_raw = raw.get("relations", [])
    if not isinstance(relations_raw, list):
        raise SceneError(source, "'relations' must be a list")
    if not isinstance(raw.get(GROUND_TRUTH_KEY, False), bool):
        raise SceneError(f"{source}: {GROUND_TRUTH_KEY}",
                         f"must be true or false, got {_short(raw[GROUND_TRUTH_KEY])}")
    if "scene_id" in raw:
        scene_id = check_scene_id(raw["scene_id"], f"{source}: scene_id")
    else:
        scene_id = scene_id_from_name(Path(source).stem)
    objects = tuple(_object(o, k, onto, source) for k, o in enumerate(raw["objects"]))
    ids: set[int] = set()
    for k, obj in enumerate(objects):
        if obj.id in ids:
            raise SceneError(f"{source}: objects[{k}]", f"duplicate object id {obj.id}")
        ids.add(obj.id)
    relations = tuple(_relation(r, k, ids, onto, source) for k, r in enumerate(relations_raw))
    extras = {key: val for key, val in raw.items() if key not in _SCENE_KEYS}
    return Scene(scene_id, objects, relations, _frozen(extras), source)


def read_json(path: str | Path, what: str = "file") -> Any:
    """Read a JSON file within :mod:`agrilogic.jsonio`'s bounds; malformed JSON becomes a
    one-line InputError with line:column, too deep a nesting or too long a number one naming the file."""
    return jsonio.read(path, what)


def load_scene(path: str | Path, onto: Ontology | None = None) -> Scene:
    """Load and check a scene JSON file."""
    return scene_from_json(read_json(path, "scene"), str(path), onto)
