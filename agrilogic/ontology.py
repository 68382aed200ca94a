"""The greenhouse ontology (paper Table 2), read from ``ontology/greenhouse.yaml``.

The YAML is the only vocabulary: the scene loader, the FACT builder, the JSON
Schemas and the verifier's vocabulary atoms all come from one :class:`Ontology`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import yaml

from agrilogic.errors import OntologyError, UnknownTokenError


def _default_path() -> Path:
    return Path(str(resources.files("agrilogic.ontology_data").joinpath("greenhouse.yaml")))


def _tokens(raw: object, key: str) -> tuple[str, ...]:
    if not isinstance(raw, list) or not raw or not all(isinstance(t, str) for t in raw):
        raise OntologyError(f"ontology: '{key}' must be a non-empty list of strings")
    return tuple(raw)


@dataclass(frozen=True)
class Ontology:
    """Vocabularies and the deterministic mappings of Eqs. (16)-(17).

    Attributes:
        classes: object classes Omega.
        attribute_kinds: kind -> tokens (ripeness, rigidity, colour).
        relations: predicates R (subject-centric).
        tasks, primitives, arms: decision-schema tokens.
        ripeness_map: colour -> ripeness (Eq. 16), applied to ``ripeness_classes`` only.
        rigidity_map: class -> rigidity (Eq. 17).
        input_kinds: attribute kinds a scene may state directly.
    """

    classes: tuple[str, ...]
    attribute_kinds: tuple[tuple[str, tuple[str, ...]], ...]
    relations: tuple[str, ...]
    tasks: tuple[str, ...]
    primitives: tuple[str, ...]
    arms: tuple[str, ...]
    ripeness_map: tuple[tuple[str, str], ...]
    ripeness_classes: tuple[str, ...]
    rigidity_map: tuple[tuple[str, str], ...]
    input_kinds: tuple[str, ...]

    @staticmethod
    @lru_cache(maxsize=4)
    def load(path: str | None = None) -> Ontology:
        """Read and check an ontology YAML (the packaged one by default)."""
        where = Path(path) if path else _default_path()
        try:
            raw = yaml.safe_load(where.read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as exc:
            raise OntologyError(f"{where}: cannot read ontology ({exc})") from exc
        if not isinstance(raw, dict):
            raise OntologyError(f"{where}: ontology must be a mapping")
        try:
            kinds = tuple((k, _tokens(v, f"attributes.{k}")) for k, v in raw["attributes"].items())
            rip = raw["ripeness_from_colour"]
            onto = Ontology(
                classes=_tokens(raw["classes"], "classes"),
                attribute_kinds=kinds,
                relations=_tokens(raw["relations"], "relations"),
                tasks=_tokens(raw["tasks"], "tasks"),
                primitives=_tokens(raw["primitives"], "primitives"),
                arms=_tokens(raw["arms"], "arms"),
                ripeness_map=tuple(sorted((str(k), str(v)) for k, v in rip["map"].items())),
                ripeness_classes=_tokens(rip["applies_to"], "ripeness_from_colour.applies_to"),
                rigidity_map=tuple(
                    sorted((str(k), str(v)) for k, v in raw["rigidity_from_class"].items())
                ),
                input_kinds=_tokens(raw["input_attribute_kinds"], "input_attribute_kinds"),
            )
        except (KeyError, AttributeError, TypeError) as exc:
            raise OntologyError(f"{where}: missing or malformed ontology entry ({exc})") from exc
        onto._check()
        return onto

    def _check(self) -> None:
        kinds = dict(self.attribute_kinds)
        for cls, rig in self.rigidity_map:
            if cls not in self.classes or rig not in kinds.get("rigidity", ()):
                raise OntologyError(f"ontology: rigidity mapping {cls} -> {rig} uses unknown tokens")
        if set(self.classes) - {c for c, _ in self.rigidity_map}:
            raise OntologyError("ontology: every class needs a rigidity (Eq. 17)")
        for col, rip in self.ripeness_map:
            if col not in kinds.get("colour", ()) or rip not in kinds.get("ripeness", ()):
                raise OntologyError(f"ontology: ripeness mapping {col} -> {rip} uses unknown tokens")

    @property
    def attribute_tokens(self) -> tuple[str, ...]:
        """Every attribute token of every kind, in file order."""
        return tuple(t for _, toks in self.attribute_kinds for t in toks)

    @property
    def input_attribute_tokens(self) -> tuple[str, ...]:
        kinds = dict(self.attribute_kinds)
        return tuple(t for k in self.input_kinds for t in kinds.get(k, ()))

    def kind_of(self, token: str) -> str | None:
        for kind, toks in self.attribute_kinds:
            if token in toks:
                return kind
        return None

    def rigidity(self, cls: str) -> str:
        """Eq. (17): the rigidity tag of a class."""
        return dict(self.rigidity_map)[cls]

    def ripeness(self, cls: str, colour: str) -> str | None:
        """Eq. (16): the ripeness a colour implies for this class, or None."""
        if cls not in self.ripeness_classes:
            return None
        return dict(self.ripeness_map).get(colour)

    def require(self, kind: str, token: object, where: str) -> str:
        """Return ``token`` if it is in vocabulary ``kind``; raise UnknownTokenError otherwise."""
        vocab = self.vocabulary(kind)
        if not isinstance(token, str) or token not in vocab:
            raise UnknownTokenError(where, token, kind, vocab)
        return token

    def vocabulary(self, kind: str) -> tuple[str, ...]:
        table = {
            "class": self.classes,
            "relation": self.relations,
            "task": self.tasks,
            "primitive": self.primitives,
            "arm": self.arms,
            "attribute": self.input_attribute_tokens,
        }
        return table[kind]
