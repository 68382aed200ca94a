"""One campaign record (a line of ``trials.jsonl``) as typed dictionaries.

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
``NotRequired``; a value with no fixed shape here (a plan's action, a feasibility step) is a
:data:`agrilogic.jsonio.JsonObject`.
"""

from __future__ import annotations

from typing import Literal, NotRequired, TypedDict

from agrilogic.jsonio import JsonObject, JsonValue


class ViolationJson(TypedDict):
    """One violation (``definitions.violation``)."""

    code: str
    message: str
    category: NotRequired[str]
    severity: NotRequired[str]
    rule: NotRequired[str]
    args: NotRequired[list[JsonValue]]


class PlanJson(TypedDict):
    """A plan as ``plan.schema.json`` (``definitions.plan``)."""

    task: str
    target_id: int | None
    cooperation: bool
    actions: list[JsonObject]
    evidence: NotRequired[JsonObject]


class ParseJson(TypedDict):
    ok: bool
    plan: NotRequired[JsonObject | None]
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


class GatesJson(TypedDict, total=False):
    """The admission gates (``agrilogic/gates.py``): tau_det [score], K_rel [relations]."""

    tau_det: float
    k_rel: int


class GateReportJson(GatesJson, total=False):
    """``facts.gates``: the gates and what they dropped (``GateReport.to_json``)."""

    dropped: list[JsonObject]


class ConfigJson(TypedDict):
    """``config``: the options the trial ran under (the schema requires two, the runner writes the rest)."""

    planner: str
    perception: str
    label: NotRequired[str]
    decoding: NotRequired[str | None]
    mix: NotRequired[str | None]
    max_repairs: NotRequired[int]
    gates: NotRequired[GatesJson]
    constants: NotRequired[dict[str, JsonValue]]  # #const overrides
    confidence: NotRequired[str]
    pair: NotRequired[str]
    index: NotRequired[int]
    scenario: NotRequired[str]
    loop: NotRequired[str]
    width: NotRequired[int]
    height: NotRequired[int]
    arms: NotRequired[str]
    robot_path: NotRequired[str | None]
    rules: NotRequired[list[str]]
    push_direction: NotRequired[str]
    tool_tilts_deg: NotRequired[list[float]]
    llm: NotRequired[JsonObject | None]  # the language model's options (agrilogic/eval/trial/spec.py)


ObjectJson = TypedDict("ObjectJson", {
    "id": int, "class": str, "bbox": list[float], "score": NotRequired[float],
    "attributes": NotRequired[list[str]], "depth": NotRequired[float | None],
    "center_3d": NotRequired[list[float] | None], "gt_id": NotRequired[int | None],
})
"""One object of a scene graph (``scene.schema.json``; ``gt_id``: a perceived object's ground-truth id)."""


class RelationJson(TypedDict):
    subject: int
    predicate: str
    object: int
    score: NotRequired[float]


class SceneGraphJson(TypedDict):
    """A scene graph as ``scene.schema.json`` (checked by :func:`agrilogic.scene.scene_from_json` where read)."""

    objects: list[ObjectJson]
    relations: NotRequired[list[RelationJson]]
    scene_id: NotRequired[str]
    image: NotRequired[JsonValue]
    camera: NotRequired[JsonValue]


class SceneJson(TypedDict, total=False):
    """``scene``: the observation (paths relative to the run directory) and the two scene graphs."""

    scene_id: str
    image: str | None
    depth: str | None
    ground_truth: SceneGraphJson
    predicted: SceneGraphJson | None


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
    draws: NotRequired[list[JsonObject]]


class FailureJson(TypedDict):
    stage: str
    message: str


class FeasibilityJson(TypedDict):
    checked: bool
    feasible: bool | None
    steps: NotRequired[list[JsonObject]]
    violations: NotRequired[list[ViolationJson]]


class SafetyEventJson(TypedDict):
    t_s: float
    kind: str
    detail: NotRequired[str]


class PushJson(TypedDict, total=False):
    """One executed push as measured in MuJoCo (``agrilogic/sim/push_loop.py``, ``PushRecord.to_json``)."""

    index: int
    object_id: int
    direction: str
    orientation: str
    contact_occluder: bool
    occluder_displacement_m: float | None
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    access_rays_total: int
    access_rays_blocked_before: int | None
    access_rays_blocked_after: int | None
    clear_after: bool


class RevisionJson(TypedDict, total=False):
    """One look of the closed loop (``agrilogic/sim/push_loop.py``)."""

    after_push: int
    verdict: str
    violations: list[str]
    reason: str | None


class LoopJson(TypedDict, total=False):
    """``execution.loop``: the closed loop's protocol, looks and revisions (``LoopResult.loop_json``)."""

    protocol: str
    max_pushes: int
    observations: int
    revisions: list[RevisionJson]
    extra_time_s: float
    end: str


class AccessJson(TypedDict, total=False):
    """An access-ray test (``agrilogic/sim/access.py``, ``AccessCheck.to_json``)."""

    rays: int
    leaf_blocked: int
    rigid_blocked: int
    clear: bool


class NoPushJson(TypedDict):
    """``execution.no_push``: the approach alone in a copy of the scene (``eval/trial/counterfactual.py``)."""

    plan: PlanJson | None
    executed: bool
    success: bool
    outcome: NotRequired[str]
    reasons: NotRequired[list[str]]
    access: NotRequired[AccessJson | None]


class ExecutionJson(TypedDict):
    executed: bool
    success: bool
    abort_reason: Literal["invalid_plan", "infeasible"] | None
    exec_time_s: float | None
    safety_events: list[SafetyEventJson]
    effect: NotRequired[str | None]
    skipped: NotRequired[bool]
    no_push: NotRequired[NoPushJson]
    pushes: NotRequired[list[PushJson]]
    loop: NotRequired[LoopJson | None]


class FlagsJson(TypedDict):
    """The trial-level indicators of Table 4 and HR (Section 4.2)."""

    psr: bool
    fne: bool
    cas: bool
    hallucination: bool


class EvidenceJson(TypedDict):
    ground_truth: bool
    admitted: bool


class ConfidenceJson(TypedDict):
    mode: str
    outcome: str | None
    planning: NotRequired[str]
    uncertain_facts: NotRequired[list[str]]
    candidate_plan: NotRequired[PlanJson | None]


class BaselineJson(TypedDict):
    planner: str
    task: str
    cooperation: bool
    target_id: int | None


class TimingJson(TypedDict):
    total_s: float
    modules: dict[str, JsonObject]
    wall_s: NotRequired[float]


class TrialJson(TypedDict):
    """One schema-valid campaign record."""

    schema_version: int
    trial_id: str
    seed: int
    config: ConfigJson
    facts: FactsJson
    reference: ReferenceJson
    attempts: list[AttemptJson]
    plan: PlanJson | None
    failure: FailureJson | None
    feasibility: FeasibilityJson
    execution: ExecutionJson
    flags: FlagsJson
    timing: TimingJson
    scene: NotRequired[SceneJson]
    occlusion_evidence: NotRequired[EvidenceJson]
    confidence: NotRequired[ConfidenceJson]
    baseline: NotRequired[BaselineJson]
