"""What a closed-loop trial is: the planner and trial configuration, the trial spec and id, and
the perception spec. (The record fields that are wall times are
:data:`agrilogic.eval.records.log.TIMING_KEYS`.)"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypedDict

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig, GatesJson
from agrilogic.jsonio import JsonObject
from perception.noise import PRESETS
from perception.shipped import DEFAULT_MODEL, model_tau_det, resolve_model

SCHEMA_VERSION = 1
#: Where each trial's observation is written, relative to the run directory.
TRIALS_DIR = "trials"
#: K_rel used for ground-truth graphs: they score every relation 1.0 and often carry more
#: than 100 relations, so the paper's K_rel = 100 would cut true relations at random.
GT_K_REL = 1_000_000


# ---------------------------------------------------------------------------------------------
# What a trial is
# ---------------------------------------------------------------------------------------------
class PlannerJson(TypedDict):
    """A planner configuration as a campaign's ``campaign.json`` and a record's ``config`` write it."""

    planner: str
    label: str
    decoding: str | None
    llm: JsonObject | None


@dataclass(frozen=True)
class PlannerSpec:
    """One planner configuration of a campaign: ``label`` names it in trial ids and reports."""

    name: str  # rules | asp | llm
    decoding: str | None = None  # llm only
    llm: Mapping[str, Any] = field(default_factory=dict)  # LLMOptions fields (llm only)

    @property
    def label(self) -> str:
        return self.name if self.name != "llm" else f"llm-{self.decoding or 'free'}"

    def to_json(self) -> PlannerJson:
        return {"planner": self.name, "label": self.label, "decoding": self.decoding,
                "llm": dict(self.llm) if self.name == "llm" else None}


@dataclass(frozen=True)
class TrialConfig:
    """Everything about the trials that does not change from one trial to the next."""

    perception: str = "gt"  # gt | noise:PRESET[@SCALE] | sgg:CHECKPOINT
    mix: str | None = "paper"
    width: int = 320
    height: int = 180
    arms: str = "robot"  # robot | proxy
    robot: str | None = None
    execute: bool = True
    tau_det: float = 0.05
    k_rel: int | None = None  # None: GT_K_REL for gt, 100 (Table 1) otherwise
    constants: tuple[str, ...] = ()
    rules: tuple[str, ...] = ()
    max_variants: int = 16
    confidence: str = "off"  # off | reobserve | conservative (agrilogic.eval.trial.withhold)
    second_view: bool = False  # a withheld decision looks again and plans on both views (trial/second_view.py)
    second_view_when: str = "withheld"  # withheld | always: every trial looks twice before deciding
    push_direction: str = "clearing"  # clearing | paper (Eq. 27): motion/clearing.py
    cart: str = "reach"  # reach | push: also park the cart where the reference push ranks better (observe.py)
    tool_tilts_deg: tuple[float, ...] | None = None  # None: the gate's default (motion/tilt.py)
    relations: str = "learned"  # learned | geometric | fused, under sgg (perception/relations)
    pixel_objects: str | None = None  # under sgg: a pixel model whose hidden objects are added (perception/pixels)
    pixel_objects_sha256: str | None = None  # that file's sha256: another file is another campaign
    loop: str = "single"  # single (the paper's) | closed: a look after every push (agrilogic/sim/push_loop.py)
    max_pushes: int = 3  # closed loop: the most pushes in a trial (push_loop.DEFAULT_MAX_PUSHES)
    at_max_pushes: str = "stop"  # closed loop, no push left, view not clear: stop | approach | withdraw (push_loop.py)
    aim: str = "none"  # closed loop, an approach whose access rays are blocked: none | access (agrilogic/sim/aim.py)
    bag: bool = False  # also write the trial as ROS 2 recordings (agrilogic/ros/trial_bag.py); output only

    @property
    def gates(self) -> GatesJson:
        return {"tau_det": self.tau_det, "k_rel": self.effective_k_rel}

    @property
    def effective_k_rel(self) -> int:
        if self.k_rel is not None:
            return self.k_rel
        return GT_K_REL if self.perception == "gt" else 100

    def to_json(self) -> JsonObject:
        out = dataclasses.asdict(self)
        del out["bag"]  # where the trial is also written, not what it is: no part of the campaign's definition
        if self.relations == "learned":  # runs from before the option define their trials as before
            del out["relations"]
        if self.pixel_objects is None:  # likewise runs from before --pixel-objects
            del out["pixel_objects"], out["pixel_objects_sha256"]
        if not self.second_view:  # likewise runs from before --second-view
            del out["second_view"]
        if self.second_view_when == "withheld":  # likewise runs from before --second-view always
            del out["second_view_when"]
        if self.loop == "single":  # likewise runs from before --loop (max_pushes only acts when closed)
            del out["loop"], out["max_pushes"]
        if self.at_max_pushes == "stop":  # likewise runs from before --at-max-pushes
            del out["at_max_pushes"]
        if self.aim == "none":  # likewise runs from before --aim
            del out["aim"]
        if self.cart == "reach":  # likewise runs from before --cart
            del out["cart"]
        out["constants"], out["rules"] = list(self.constants), list(self.rules)
        out["gates"] = self.gates
        return out


@dataclass(frozen=True)
class TrialSpec:
    """One trial: its index in the campaign, pair id (shared by every planner), seed, scenario."""

    index: int
    pair_id: str
    seed: int
    scenario: str


def trial_id(pair_id: str, label: str) -> str:
    """The record's unique id: the trial's pair id and the planner label."""
    return f"{pair_id}-{label}"


def parse_perception(spec: str) -> tuple[str, str | None, float]:
    """``gt`` | ``noise:PRESET[@SCALE]`` | ``sgg:CHECKPOINT`` -> (kind, argument, relation scale).

    Raises:
        InputError: an unknown kind, preset or a bad scale.
    """
    kind, _, arg = spec.partition(":")
    if kind == "gt" and not arg:
        return "gt", None, 1.0
    if kind == "noise" and arg:
        name, _, scale = arg.partition("@")
        if name not in PRESETS:
            raise InputError("--perception", f"unknown noise preset {name!r} (expected one of: "
                             f"{', '.join(PRESETS)})")
        try:
            q = float(scale) if scale else 1.0
        except ValueError:
            raise InputError("--perception", f"relation scale must be a number, got {scale!r}") from None
        if not (math.isfinite(q) and q >= 0):
            raise InputError("--perception", f"relation scale must be >= 0, got {scale!r}")
        return "noise", name, q
    if kind == "sgg" and arg:
        return "sgg", arg, 1.0
    if spec == "sgg":  # the shipped simulated-canopy model
        return "sgg", DEFAULT_MODEL, 1.0
    raise InputError("--perception", f"expected gt, noise:PRESET[@SCALE], sgg or sgg:CHECKPOINT, got {spec!r}")


def default_tau_det(perception: str) -> float:
    """tau_det when none is given: under ``sgg[:CHECKPOINT]`` the model's own operating point
    (``perception.shipped.model_tau_det``), else (and for a model that names none) Table 1's 0.05.

    Raises:
        InputError: a bad perception spec or model folder.
    """
    kind, arg, _ = parse_perception(perception)
    return model_tau_det(resolve_checkpoint(str(arg))) if kind == "sgg" else AdmissionConfig().tau_det


def resolve_checkpoint(spec: str) -> Path:
    """The model folder of ``sgg:CHECKPOINT`` (a path, a shipped model's name such as
    ``sim-motifs``, or a run name under the model cache); ``perception.shipped.resolve_model``.

    Raises:
        InputError: one line, when there is no such model folder or it has no checkpoint.
    """
    try:
        return resolve_model(spec)
    except InputError as exc:
        raise InputError(f"sgg:{spec}", exc.problem) from None
