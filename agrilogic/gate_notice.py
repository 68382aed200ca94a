"""Relations the admission gates dropped that the chosen decision's rules read.

The gates (Section 3.2.5, :mod:`agrilogic.gates`) decide what g(.) sees; a plan is then chosen
without what they dropped. To say when that matters, every relation dropped between two admitted
objects (over K_rel, or the second predicate of its pair) is put back and the chosen plan verified
again with the same rules (asp/verify/*.lp): a restored relation that the plan's support
(verify/support.lp) or one of its violations cites is one this decision's rules read. No list of
predicates lives here; the verifier's own answer decides.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from agrilogic.facts import FactSet, RelationFact
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.verify import Verifier

#: The gate reasons of a relation whose two objects were admitted (a dangling one lost an object).
RESTORABLE = ("over_k_rel", "pair_duplicate")


@dataclass(frozen=True)
class DroppedRead:
    """A relation the gates dropped (``reason``) that the verifier reads for the chosen plan:
    ``cites`` says how (``support`` or a violation code, with its severity)."""

    atom: str  # rel(I,R,J)
    reason: str
    cites: tuple[str, ...]

    def to_json(self) -> dict[str, object]:
        return {"relation": self.atom, "reason": self.reason, "cited_by": list(self.cites)}


def _atom(subject: int, predicate: str, obj: int) -> str:
    return f"rel({subject},{predicate},{obj})"


def dropped_reads(verifier: Verifier, scene: Scene, facts: FactSet, plan: Plan | None) -> tuple[DroppedRead, ...]:
    """The dropped relations of ``facts.gates`` that ``verifier`` reads for ``plan`` once restored
    (``scene`` is the scene before the gates); empty without a plan or without such drops."""
    if plan is None:
        return ()
    reasons = {d.item: d.reason for d in facts.gates.dropped
               if len(d.item) == 3 and d.kind == "relation" and d.reason in RESTORABLE}  # a relation's triplet
    if not reasons:
        return ()
    permille = {(r.subject, r.predicate, r.object): int(round(r.score * 1000)) for r in scene.relations}
    restored = [RelationFact(int(s), str(p), int(o), permille.get((s, p, o), 1000))
                for (s, p, o) in reasons]
    relations = tuple(sorted(facts.relations + tuple(restored), key=lambda r: (r.subject, r.predicate, r.object)))
    check = verifier.check_plan(replace(facts, relations=relations), plan)
    cites: dict[str, list[str]] = {}
    for _claim, fact in check.support:
        cites.setdefault(fact, []).append("support")
    for v in check.violations:
        if v.detail is not None:
            cites.setdefault(v.detail, []).append(f"{v.severity} {v.code}")
    out = []
    for (s, p, o), reason in sorted(reasons.items(), key=lambda kv: tuple(str(x) for x in kv[0])):
        atom = _atom(int(s), str(p), int(o))
        if atom in cites:
            out.append(DroppedRead(atom, reason, tuple(dict.fromkeys(cites[atom]))))
    return tuple(out)


def notice_line(reads: tuple[DroppedRead, ...], k_rel: int, n_relations: int) -> str | None:
    """One line for ``agrilogic plan``: which dropped relations the decision's rules read, and how
    to keep them; None when there are none."""
    if not reads:
        return None
    items = ", ".join(f"{r.atom} ({r.reason}: {', '.join(r.cites)})" for r in reads)
    hint = (f"; --k-rel {n_relations} keeps every relation" if any(r.reason == "over_k_rel" for r in reads)
            and n_relations > k_rel else "")
    return f"gates: dropped {items}, which this decision's rules read{hint}"
