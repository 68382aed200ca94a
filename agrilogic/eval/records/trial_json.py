"""One campaign record (a line of ``trials.jsonl``) as typed dictionaries.

The same types are what the campaign's runner builds (:mod:`agrilogic.eval.trial.record_build`) and
what a schema-checked line reads as: one :class:`TrialJson`, written once. A block's type lives with
the module that makes it: the plan's :class:`~agrilogic.plan.PlanJson`, a violation's
:class:`~agrilogic.violation.ViolationJson`, the gates' :class:`~agrilogic.gates.GateReportJson`, the
confidence check's :class:`~agrilogic.confidence.ConfidenceJson`; the ``execution`` block is in
:mod:`agrilogic.eval.records.execution_json` and the ``scene`` and ``second_view`` blocks in
:mod:`agrilogic.eval.records.scene_json` (all re-exported here).

The published schema, ``agrilogic/schemas/trial.schema.json``, is the definition of a record;
:func:`agrilogic.eval.records.lines.parse_record` and
:func:`agrilogic.eval.records.lines.schema_checked` hand a record on as a :class:`TrialJson`
only once it passed that schema, so the report, the metrics, the resume and the replays read
its fields with their kinds. The schema leaves some objects open; their extra keys are typed
as the campaign's runner writes them (``agrilogic/eval/trial/run.py``,
``agrilogic/sim/push_loop.py``, ``agrilogic/eval/trial/counterfactual.py``): ``execution.pushes``,
``execution.loop``, ``execution.no_push``, ``config.pair``, ``config.index`` and the trial options
under ``config``. A hand-edited log can break those (the schema does not check them), which is
why the readers of a received log (``agrilogic/eval/replay/trust.py``, the replanner) still
check the kinds they rely on. A field that is optional, or absent in older records, is
``NotRequired``; a value with no fixed shape here (a planner's ``planner_extra``, a second
view's fusion) is a :data:`agrilogic.jsonio.JsonObject`.
"""

from __future__ import annotations

from typing import NotRequired, TypedDict

from agrilogic.confidence import ConfidenceJson
from agrilogic.eval.records.execution_json import (
    AccessJson,
    AimJson,
    BlockJson,
    ExecActionJson,
    ExecutionJson,
    LoopJson,
    NoPushJson,
    OutcomeJson,
    PushJson,
    RanJson,
    RevisionJson,
    SafetyEventJson,
)
from agrilogic.eval.records.scene_json import (
    ObjectJson,
    RelationJson,
    SceneGraphJson,
    SceneJson,
    SecondViewBlockJson,
    SecondViewJson,
    ViewJson,
)
from agrilogic.gates import GateReportJson, GatesJson
from agrilogic.jsonio import JsonObject, JsonValue
from agrilogic.plan import PlanJson
from agrilogic.violation import ViolationJson


class ParseJson(TypedDict):
    ok: bool
    plan: NotRequired[PlanJson | JsonObject | None]
    error: NotRequired[str | None]


class AttemptJson(TypedDict):
    """One generation (``definitions.attempt``): the first plan, then each repair."""

    index: int
    kind: str
    prompt: str | None
    raw: str | None
    parse: ParseJson
    violations: list[ViolationJson]
    hallucinated: NotRequired[bool]
    repair: NotRequired[str | None]
    latency_s: NotRequired[float]
    tokens_in: NotRequired[int]  # the language model's (agrilogic/eval/trial/planning.py)
    tokens_out: NotRequired[int]
    generation_s: NotRequired[float]
    verification_s: NotRequired[float]


class ConfigJson(TypedDict):
    """``config``: the options the trial ran under (the schema requires two, the runner writes the rest)."""

    planner: str
    perception: str
    label: NotRequired[str]
    decoding: NotRequired[str | None]
    mix: NotRequired[str | None]
    max_repairs: NotRequired[int]
    gates: NotRequired[GatesJson]
    constants: NotRequired[dict[str, str]]  # #const overrides
    confidence: NotRequired[str]
    pair: NotRequired[str]
    index: NotRequired[int]
    scenario: NotRequired[str]
    loop: NotRequired[str]
    max_pushes: NotRequired[int]
    at_max_pushes: NotRequired[str]  # written only when not "stop"
    aim: NotRequired[str]  # written only when not "none" (agrilogic/sim/aim.py)
    cart: NotRequired[str]  # written only when not "reach" (agrilogic/eval/trial/observe.py)
    pixel_objects: NotRequired[str]  # the pixel model's path, written only when set (perception/pixels)
    width: NotRequired[int]
    height: NotRequired[int]
    execute: NotRequired[bool]
    arms: NotRequired[str]
    robot: NotRequired[str | None]  # the robot's label (None: the proxy arms)
    robot_path: NotRequired[str | None]
    rules: NotRequired[list[str]]
    push_direction: NotRequired[str]
    tool_tilts_deg: NotRequired[list[float] | None]
    variant: NotRequired[int]  # the canopy variant drawn (agrilogic/eval/trial/observe.py)
    llm: NotRequired[JsonObject | None]  # the language model's options (agrilogic/eval/trial/spec.py)


class FactsJson(TypedDict):
    ground_truth: list[str]
    admitted: list[str]
    gates: NotRequired[GateReportJson]


class ReferenceJson(TypedDict):
    """``reference``: the rule sheet's decision d_ref = (tau, c, eta) of Eq. (34)."""

    task: str
    cooperation: bool
    target_id: int | None
    cooperation_rule: NotRequired[str]
    cooperation_occlusion: NotRequired[bool]
    approach_access: NotRequired[JsonObject | None]
    rule: NotRequired[str]
    matches_scenario: NotRequired[bool]
    feasible: NotRequired[bool | None]  # the reference plan passed the motion gate (agrilogic/sim/labels.py)
    candidates_tried: NotRequired[int]
    redraws: NotRequired[int]
    redraws_infeasible: NotRequired[int]
    placement: NotRequired[JsonValue]  # the kept cart stop (null: the default; agrilogic/sim/placement.py)
    placements_tried: NotRequired[int]
    push_tier: NotRequired[int | None]  # the reference push's clearance tier (agrilogic/sim/labels.py)
    draws: NotRequired[list[JsonObject]]


class FailureJson(TypedDict):
    stage: str
    message: str


class StepJson(TypedDict):
    index: int
    primitive: str
    object_id: int
    feasible: bool
    ik_ok: bool | None
    collision_free: bool | None
    path_found: bool | None
    reason: str | None
"""One screened action (``agrilogic/eval/trial/motion_check.py`` ``Screening.steps``; None: the proxy's)."""


class FeasibilityJson(TypedDict):
    checked: bool
    feasible: bool | None
    steps: NotRequired[list[StepJson]]
    violations: NotRequired[list[ViolationJson]]
    screener: NotRequired[str]  # robot | proxy


class FlagsJson(TypedDict):
    """The trial-level indicators of Table 4 and HR (Section 4.2)."""

    psr: bool
    fne: bool
    cas: bool
    hallucination: bool


class EvidenceJson(TypedDict):
    ground_truth: bool
    admitted: bool


class BaselineJson(TypedDict):
    planner: str
    task: str
    cooperation: bool
    target_id: int | None


class TimingJson(TypedDict):
    total_s: float
    modules: dict[str, JsonObject]
    wall_s: NotRequired[float]


class RecordHeadJson(TypedDict):
    """The blocks every campaign record has, up to ``planner_extra`` (:class:`TrialJson`)."""

    schema_version: int
    trial_id: str
    seed: int
    config: ConfigJson
    scene: NotRequired[SceneJson]
    facts: FactsJson
    reference: ReferenceJson
    attempts: list[AttemptJson]
    plan: PlanJson | None
    failure: FailureJson | None
    feasibility: FeasibilityJson
    execution: ExecutionJson
    flags: FlagsJson
    baseline: NotRequired[BaselineJson]
    planner_extra: NotRequired[JsonObject]  # the planner's own (agrilogic/eval/trial/planning.py)


class RecordBlocksJson(TypedDict, total=False):
    """The optional blocks, each only when there is one: the confidence check (``--confidence``),
    the second view the plan was made on, the occlusion evidence of the decision's target."""

    confidence: ConfidenceJson
    second_view: SecondViewBlockJson
    occlusion_evidence: EvidenceJson


class RecordTimingJson(TypedDict):
    """The last block: wall times and memory (agrilogic/eval/records/log.py ``TIMING_KEYS``)."""

    timing: TimingJson


class TrialJson(RecordHeadJson, RecordBlocksJson, RecordTimingJson):
    """One campaign record: what the campaign's runner builds
    (:meth:`agrilogic.eval.trial.record_build.RecordParts.to_json`: :class:`RecordHeadJson`,
    :class:`RecordBlocksJson`, :class:`RecordTimingJson`, in that order) and what a schema-valid
    line reads as."""


__all__ = [
    "AccessJson",
    "AimJson",
    "AttemptJson",
    "BaselineJson",
    "BlockJson",
    "ConfidenceJson",
    "ConfigJson",
    "EvidenceJson",
    "ExecActionJson",
    "ExecutionJson",
    "FactsJson",
    "FailureJson",
    "FeasibilityJson",
    "FlagsJson",
    "GateReportJson",
    "GatesJson",
    "LoopJson",
    "NoPushJson",
    "OutcomeJson",
    "ObjectJson",
    "ParseJson",
    "PlanJson",
    "PushJson",
    "RanJson",
    "RecordBlocksJson",
    "RecordHeadJson",
    "RecordTimingJson",
    "ReferenceJson",
    "RelationJson",
    "RevisionJson",
    "SafetyEventJson",
    "SceneGraphJson",
    "SceneJson",
    "SecondViewBlockJson",
    "SecondViewJson",
    "StepJson",
    "TimingJson",
    "TrialJson",
    "ViewJson",
    "ViolationJson",
]
