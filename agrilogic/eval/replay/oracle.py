"""The oracle replay: every trial re-planned on its ground-truth FACTs.

* **Oracle replay** re-plans every trial on the *ground-truth* FACTs (the ground-truth graph
  through the same g(.), with K_rel large enough to keep every relation). The decision
  agreement it reaches is the headroom the planner has once perception is perfect; the paper
  could only bound it (its 0.96 for cooperation, the deductive "if every perception flip were
  corrected").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypedDict

from agrilogic.eval.records.log import truth_ids
from agrilogic.eval.records.trial_json import PlanJson, TrialJson
from agrilogic.eval.replay.replanner import Decision, DecisionJson, Replanner, admitted_scene, agrees, decision_of
from agrilogic.eval.trial.spec import GT_K_REL


class OracleJson(TypedDict):
    """One :class:`OracleRow` in ``replay.json``."""

    trial_id: str
    planner: str
    logged: DecisionJson
    replayed_on_admitted: DecisionJson
    reproduced: bool
    oracle: DecisionJson
    logged_agrees: dict[str, bool]
    oracle_agrees: dict[str, bool]


@dataclass(frozen=True)
class OracleRow:
    trial_id: str
    planner: str
    logged: Decision
    replayed_admitted: Decision
    oracle: Decision
    logged_agrees: dict[str, bool]
    oracle_agrees: dict[str, bool]

    @property
    def reproduced(self) -> bool:
        return self.logged == self.replayed_admitted

    def to_json(self) -> OracleJson:
        return {"trial_id": self.trial_id, "planner": self.planner, "logged": list(self.logged),
                "replayed_on_admitted": list(self.replayed_admitted), "reproduced": self.reproduced,
                "oracle": list(self.oracle), "logged_agrees": self.logged_agrees,
                "oracle_agrees": self.oracle_agrees}


def _logged_plan(record: TrialJson) -> PlanJson | None:
    """The logged decision as the planner made it: an infeasible-aborted plan still counts."""
    return record.get("plan")


def oracle_replay(records: Sequence[TrialJson], check_reproduced: bool = True) -> list[OracleRow]:
    """Re-plan every record on the ground-truth FACTs (and, to check, on its admitted FACTs)."""
    rows = []
    for record in records:
        rp = Replanner(record)
        ref = record["reference"]
        gt_scene = record["scene"]["ground_truth"]
        oracle = decision_of(rp.plan(rp.facts(gt_scene, GT_K_REL), gt_scene))
        logged = decision_of(_logged_plan(record))
        if check_reproduced:
            admitted = admitted_scene(record)
            again = decision_of(rp.plan(rp.facts(admitted), admitted))
        else:
            again = logged
        rows.append(OracleRow(str(record["trial_id"]), rp.spec.name if rp.spec.name != "llm" else
                              f"llm-{rp.spec.decoding or 'free'}", logged, again, oracle,
                              agrees(logged, ref, truth_ids(record)), agrees(oracle, ref)))
    return rows
